"""The radio model against values computed by hand from the paper's formulas (Section II).

Expected values are written out with ``math`` here, independently of uav_cellular_model.radio.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.special import exp1

from uav_msgs_py.scenario import load_scenario
from uav_cellular_model.levels import DISCONNECTED, MARGINAL, SinrLevels
from uav_cellular_model.radio import (GAIN_LEVELS, RadioModel, gbs_gain, path_loss, received_power,
                                      serving_sinr, sinr_per_gbs, to_db, uav_gain)

SHIPPED = load_scenario("paper")
H_B, H_V = 32.0, 50.0          # paper: GBS height, UAV altitude
TILT, BW3DB, G_M = 10.0, 15.0, 20.0
SHIPPED_G_M = 15.0             # the shipped paper scenario's G_m (docs/assumptions.md)
# The hand computations below were made for G_m = 20 dB; they check the formulas, so they run on
# the shipped scenario with only G_m put back to 20 dB.
PAPER = dataclasses.replace(SHIPPED, radio=dataclasses.replace(SHIPPED.radio, max_attenuation_db=G_M))
RADIO = PAPER.radio
P_W = 10.0 ** (1.0 / 10.0)     # P_B = 1 dBW
NOISE = 1e-6
ALPHA = 2.0
DISTANCES = (0.0, 50.0, 100.0, 300.0)


def hand_theta_deg(d: float, h_b: float = H_B, h_v: float = H_V) -> float:
    """atan((H_B - H_V)/d) in degrees; straight above/below the mast at d = 0."""
    if d == 0.0:
        return math.copysign(90.0, h_b - h_v)
    return math.degrees(math.atan((h_b - h_v) / d))


def hand_gb_db(d: float, h_v: float = H_V, tilt: float = TILT, bw: float = BW3DB,
               gm: float = G_M) -> float:
    """G_B in dB: -min(12 ((theta - tilt)/theta_3dB)^2, G_m)."""
    return -min(12.0 * ((hand_theta_deg(d, H_B, h_v) - tilt) / bw) ** 2, gm)


def hand_gv(d: float, h_v: float = H_V) -> float:
    return (h_v - H_B) / math.sqrt(d * d + (h_v - H_B) ** 2)


def hand_loss(d: float, h_v: float = H_V) -> float:
    return (d * d + (H_B - h_v) ** 2) ** (ALPHA / 2.0)


def hand_power(d: float) -> float:
    return P_W * 10.0 ** (hand_gb_db(d) / 10.0) * hand_gv(d) / hand_loss(d)


def toy(positions: list[list[float]], active: list[bool] | None = None):
    """The paper's radio over a hand-placed set of GBSs."""
    xy = np.asarray(positions, dtype=float)
    act = np.ones(len(xy), bool) if active is None else np.asarray(active, bool)
    return dataclasses.replace(PAPER, gbs_xy=xy, gbs_active=act)


def test_paper_radio_parameters_are_the_ones_hand_computed_here():
    radio = SHIPPED.radio
    assert (radio.gbs_height_m, SHIPPED.uav.altitude_m) == (H_B, H_V)
    assert (radio.tilt_deg, radio.beamwidth_3db_deg, radio.max_attenuation_db) == (TILT, BW3DB, SHIPPED_G_M)
    assert dataclasses.replace(radio, max_attenuation_db=G_M) == RADIO
    assert RADIO.tx_power_w == pytest.approx(P_W)
    assert (RADIO.noise_power_w, RADIO.pathloss_exponent) == (NOISE, ALPHA)


@pytest.mark.parametrize("d", DISTANCES)
def test_gbs_gain_matches_hand_formula(d):
    assert gbs_gain(np.array(d), RADIO, H_V) == pytest.approx(10.0 ** (hand_gb_db(d) / 10.0), rel=1e-12)


def test_gbs_gain_floor_and_main_lobe_by_hand():
    # d = 0, 50, 100 m: |theta - tilt| >= 20.2 deg -> 12 (..)^2 > 20 dB: the G_m floor.
    for d in (0.0, 50.0, 100.0):
        assert 12.0 * ((hand_theta_deg(d) - TILT) / BW3DB) ** 2 > G_M
        assert to_db(gbs_gain(np.array(d), RADIO, H_V)) == pytest.approx(-G_M)
    # d = 300 m: theta = -atan(18/300) = -3.434 deg, 12 (13.434/15)^2 = 9.625 dB < G_m.
    theta = -math.degrees(math.atan(18.0 / 300.0))
    assert theta == pytest.approx(-3.4336, abs=1e-4)
    assert to_db(gbs_gain(np.array(300.0), RADIO, H_V)) == pytest.approx(
        -12.0 * ((theta - 10.0) / 15.0) ** 2, abs=1e-9)
    assert to_db(gbs_gain(np.array(300.0), RADIO, H_V)) == pytest.approx(-9.625, abs=1e-3)
    # floor / main-lobe boundary: 12 (x/15)^2 = 20 -> theta = 10 - 19.365 deg -> d = 18/tan(9.365 deg)
    d_edge = 18.0 / math.tan(math.radians(15.0 * math.sqrt(20.0 / 12.0) - 10.0))
    assert d_edge == pytest.approx(109.2, abs=0.1)
    assert to_db(gbs_gain(np.array(d_edge - 1.0), RADIO, H_V)) == pytest.approx(-G_M)
    assert to_db(gbs_gain(np.array(d_edge + 1.0), RADIO, H_V)) > -G_M


def test_gbs_gain_boresight_and_3db_edges_below_the_mast():
    # A receiver below the mast (20 m) sees the beam centre: theta = tilt -> 0 dB;
    # theta = tilt -/+ theta_3dB/2 -> exactly -3 dB (the meaning of the 3 dB beamwidth).
    h_low = 20.0
    d_bore = (H_B - h_low) / math.tan(math.radians(TILT))
    assert to_db(gbs_gain(np.array(d_bore), RADIO, h_low)) == pytest.approx(0.0, abs=1e-9)
    for theta in (TILT - BW3DB / 2.0, TILT + BW3DB / 2.0):
        d = (H_B - h_low) / math.tan(math.radians(theta))
        assert to_db(gbs_gain(np.array(d), RADIO, h_low)) == pytest.approx(-3.0, abs=1e-9)


def test_gbs_gain_is_an_attenuation_not_a_gain():
    # The printed linear formula 10^(-min(-1.2(..)^2, G_m/10)) would exceed 1; ours never does.
    d = np.linspace(0.0, 2000.0, 4001)
    g = gbs_gain(d, RADIO, H_V)
    assert np.all(g <= 1.0) and np.all(g >= 10.0 ** (-G_M / 10.0) * (1 - 1e-12))


@pytest.mark.parametrize("d", DISTANCES)
def test_uav_gain_and_path_loss_match_hand_formula(d):
    assert uav_gain(np.array(d), H_B, H_V) == pytest.approx(hand_gv(d), rel=1e-12)
    assert path_loss(np.array(d), H_B, H_V, ALPHA) == pytest.approx(hand_loss(d), rel=1e-12)


def test_uav_gain_and_path_loss_spot_values():
    assert uav_gain(np.array(0.0), H_B, H_V) == pytest.approx(1.0)
    assert uav_gain(np.array(50.0), H_B, H_V) == pytest.approx(18.0 / math.sqrt(2824.0))
    assert path_loss(np.array(100.0), H_B, H_V, ALPHA) == pytest.approx(10324.0)
    assert path_loss(np.array(100.0), H_B, H_V, 3.0) == pytest.approx(10324.0 ** 1.5)


def _hand_sinrs(dists: list[float]) -> list[float]:
    powers = [hand_power(d) for d in dists]
    return [p / (NOISE + sum(powers) - p) for p in powers]


@pytest.mark.parametrize("d", DISTANCES)
def test_sinr_two_gbs_toy(d):
    # GBS A at (0, 0), GBS B at (300, 0); the UAV at (d, 0): distances d and |300 - d|.
    scen = toy([[0.0, 0.0], [300.0, 0.0]])
    pos = np.array([[d, 0.0]])
    power = received_power(pos, scen.gbs_xy, RADIO, H_V)[0]
    assert power == pytest.approx([hand_power(d), hand_power(abs(300.0 - d))], rel=1e-12)
    expected = _hand_sinrs([d, abs(300.0 - d)])
    assert sinr_per_gbs(power, NOISE) == pytest.approx(expected, rel=1e-12)
    sinr, best = RadioModel(scen).sinr(pos)
    assert best[0] == int(np.argmax(expected))
    assert sinr[0] == pytest.approx(max(expected), rel=1e-12)


@pytest.mark.parametrize("d", DISTANCES)
def test_sinr_three_gbs_toy_and_association(d):
    # A (0, 0), B (300, 0), C (0, 100); UAV at (d, 0).
    scen = toy([[0.0, 0.0], [300.0, 0.0], [0.0, 100.0]])
    dists = [d, abs(300.0 - d), math.hypot(d, 100.0)]
    expected = _hand_sinrs(dists)
    sinr, best = RadioModel(scen).sinr(np.array([d, 0.0]))
    assert int(best) == int(np.argmax(expected))
    assert float(sinr) == pytest.approx(max(expected), rel=1e-12)


def test_sinr_spot_value_at_the_mast():
    # Right above A (d = 0) with B at 300 m: S_A = P 10^-2 * 1 / 324, S_B = P 10^-0.9625 (18/300.54)/90324.
    s_a = P_W * 0.01 * 1.0 / 324.0
    gb_b = 10.0 ** (-12.0 * ((-math.degrees(math.atan(18 / 300)) - 10.0) / 15.0) ** 2 / 10.0)
    s_b = P_W * gb_b * (18.0 / math.sqrt(300.0 ** 2 + 18.0 ** 2)) / (300.0 ** 2 + 18.0 ** 2)
    sinr, best = RadioModel(toy([[0.0, 0.0], [300.0, 0.0]])).sinr(np.array([0.0, 0.0]))
    assert int(best) == 0
    assert float(sinr) == pytest.approx(s_a / (NOISE + s_b), rel=1e-12)
    assert to_db(float(sinr)) == pytest.approx(10 * math.log10(s_a / (NOISE + s_b)), abs=1e-9)


def test_association_picks_the_largest_sinr():
    rng = np.random.default_rng(3)
    power = rng.uniform(1e-9, 1e-5, size=(500, 7))
    sinr, best = serving_sinr(power, NOISE)
    per = sinr_per_gbs(power, NOISE)
    assert np.array_equal(best, per.argmax(axis=-1))
    assert np.allclose(sinr, per.max(axis=-1), rtol=0, atol=0)


def test_switched_off_gbs_do_not_contribute():
    de1 = load_scenario("de1")
    off = np.flatnonzero(~de1.gbs_active)
    assert list(off) == [5, 6]
    pos = np.vstack([de1.gbs_xy[off], [[200.0, 150.0], [20.0, 20.0]]])
    full_power = RadioModel(SHIPPED).power(pos)
    kept = np.delete(full_power, off, axis=1)
    assert np.allclose(RadioModel(de1).power(pos), kept, rtol=1e-12)
    # by hand: SINR over the 10 remaining GBSs only
    sinr, _ = RadioModel(de1).sinr(pos)
    hand = (kept / (NOISE + kept.sum(axis=1, keepdims=True) - kept)).max(axis=1)
    assert np.allclose(sinr, hand, rtol=1e-12)
    # and switching them off changes what a UAV above them sees
    assert not np.allclose(sinr[:2], RadioModel(SHIPPED).sinr(pos[:2])[0])


def test_measured_sinr_is_reproducible_for_a_seed():
    model = RadioModel(PAPER)
    pos = np.array([[10.0, 20.0], [200.0, 150.0], [390.0, 290.0]])
    a, sa = model.measure(pos, np.random.default_rng(42))
    b, sb = model.measure(pos, np.random.default_rng(42))
    c, _ = model.measure(pos, np.random.default_rng(43))
    assert np.array_equal(a, b) and np.array_equal(sa, sb)
    assert not np.array_equal(a, c)
    assert a.shape == (3,) and np.all(a > 0)
    assert np.array_equal(sa, model.sinr(pos)[1])


def test_expected_measurement_matches_closed_form_one_interferer():
    # E[S h0 / (N + I h1)] = S E[1/(N + I h1)] = (S/I) e^{N/I} E1(N/I) for unit-mean exponentials.
    scen = toy([[0.0, 0.0], [300.0, 0.0]])
    model = RadioModel(scen)
    for d in (0.0, 80.0, 150.0, 260.0):
        power = model.power(np.array([d, 0.0]))
        s, i = float(power.max()), float(power.min())
        x = NOISE / i
        closed = s / i * math.exp(x) * float(exp1(x))
        assert float(model.expected_measurement(np.array([[d, 0.0]]))[0]) == pytest.approx(closed, rel=1e-4)


def _positions(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0, 400, n), rng.uniform(0, 300, n)])


def test_measured_mean_converges_to_expected_measurement():
    """Mean abs relative error of N_m-draw means shrinks like 1/sqrt(N_m).

    Per-sample coefficient of variation is ~1 - 1.5, so the expected errors are roughly
    0.3, 0.1 and 0.01 for N_m = 10, 100, 10000; the bounds below are several times looser.
    """
    model = RadioModel(PAPER)
    pos = _positions(40, seed=11)
    target = model.expected_measurement(pos)
    rng = np.random.default_rng(2024)
    errors = {}
    for n, repeats in ((10, 50), (100, 20), (10000, 3)):
        rel = [np.abs(model.measure(pos, rng, draws=n)[0] / target - 1.0) for _ in range(repeats)]
        errors[n] = float(np.mean(rel))
    assert errors[10] > errors[100] > errors[10000]
    assert errors[10] / errors[100] > 2.0          # sqrt(10) ~ 3.2 expected
    assert errors[100] / errors[10000] > 5.0       # sqrt(100) = 10 expected
    assert errors[10000] < 0.03
    assert errors[100] < 0.3


def test_measured_mean_matches_an_independent_monte_carlo():
    # Our own fading draws, not RadioModel.measure: the model's E[.] must agree within 2%.
    model = RadioModel(PAPER)
    pos = _positions(8, seed=5)
    power = model.power(pos)
    k = power.argmax(axis=1)
    rng = np.random.default_rng(99)
    h = rng.exponential(size=(100000, *power.shape))
    faded = h * power
    signal = faded[:, np.arange(len(pos)), k]
    mc = (signal / (NOISE + faded.sum(axis=2) - signal)).mean(axis=0)
    assert np.allclose(model.expected_measurement(pos), mc, rtol=0.02)


def test_jensen_gap_measured_mean_exceeds_no_fading_sinr():
    model = RadioModel(SHIPPED)
    xs, ys = np.arange(5.0, 400.0, 10.0), np.arange(5.0, 300.0, 10.0)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    sinr, _ = model.sinr(grid)
    expected = np.concatenate([model.expected_measurement(grid[i:i + 400])
                               for i in range(0, len(grid), 400)])
    gap_db = to_db(expected) - to_db(sinr)
    assert np.all(gap_db > 0.0)
    median = float(np.median(gap_db))
    print(f"\nJensen gap over the paper map (10 m grid): median {median:.3f} dB, "
          f"mean {gap_db.mean():.3f} dB, p10 {np.percentile(gap_db, 10):.3f}, "
          f"p90 {np.percentile(gap_db, 90):.3f}, max {gap_db.max():.3f} dB")
    assert 0.3 < median < 0.8


def test_fading_gain_levels_are_exp1_to_one_part_in_65536():
    levels = np.sort(GAIN_LEVELS.astype(float))
    assert len(levels) == 2 ** 16 and np.all(np.diff(levels) > 0)
    assert levels.mean() == pytest.approx(1.0, abs=1e-7)            # E[h] = 1
    assert levels.var() == pytest.approx(1.0, abs=3e-5)              # Var[h] = 1 (bins lose 1.6e-5)
    # each level is the mean of its equiprobable quantile bin, so the CDFs agree at every bin edge
    # and differ by less than one bin's probability in between
    edges = -np.log1p(-np.arange(1, 2 ** 16) / 2 ** 16)
    assert np.all((levels[:-1] < edges) & (edges < levels[1:]))
    cdf_gap = np.abs(np.arange(1, 2 ** 16 + 1) / 2 ** 16 - (1.0 - np.exp(-levels)))
    assert cdf_gap.max() <= 2.0 ** -16


def _old_sampler(model: RadioModel, positions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Measured SINR as drawn before the 16-bit gain levels: float32 Exp(1) gains from numpy."""
    power = model.power(positions)
    serving = power.argmax(axis=1)
    h = rng.standard_exponential((len(positions), model.radio.measurements, power.shape[1]),
                                 dtype=np.float32)
    faded = h * power[:, None, :].astype(np.float32)
    signal = np.take_along_axis(faded, serving[:, None, None], axis=2)[..., 0]
    return (signal / (np.float32(model.noise_w) + faded.sum(axis=2) - signal)).mean(axis=1,
                                                                                    dtype=np.float64)


def test_measured_sinr_statistics_match_the_float32_exponential_sampler():
    """Mean, spread and disconnection probability of the measured SINR, new sampler against old.

    At four fixed paper positions (one where the expected measurement sits at T_s, so that about
    half the measurements disconnect), 4000 measurements of each sampler; bounds are about 4
    standard errors of the difference.
    """
    model = RadioModel(SHIPPED)
    xs, ys = np.arange(5.0, 400.0, 10.0), np.arange(5.0, 300.0, 10.0)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)[::7]
    edge = grid[np.argmin(np.abs(to_db(model.expected_measurement(grid)) - SHIPPED.radio.sinr_threshold_db))]
    positions = np.array([edge, [10.0, 20.0], [200.0, 150.0], [330.0, 60.0]])
    repeats = 4000
    rows = np.repeat(positions, repeats, axis=0)
    new = model.measure(rows, np.random.default_rng(7))[0].reshape(len(positions), repeats)
    old = _old_sampler(model, rows, np.random.default_rng(8)).reshape(len(positions), repeats)
    new_db, old_db = to_db(new), to_db(old)
    se = np.sqrt((new.var(axis=1) + old.var(axis=1)) / repeats)
    assert np.all(np.abs(new.mean(axis=1) - old.mean(axis=1)) < 4.0 * se), (new.mean(1), old.mean(1))
    assert np.allclose(new_db.std(axis=1), old_db.std(axis=1), rtol=0.07), (new_db.std(1), old_db.std(1))
    lost_new = (new_db < SHIPPED.radio.sinr_threshold_db).mean(axis=1)
    lost_old = (old_db < SHIPPED.radio.sinr_threshold_db).mean(axis=1)
    assert 0.2 < lost_new[0] < 0.8
    assert np.all(np.abs(lost_new - lost_old) < 0.045), (lost_new, lost_old)
    print(f"\nmeasured SINR, new vs old sampler: mean {new_db.mean(1).round(3)} vs "
          f"{old_db.mean(1).round(3)} dB, std {new_db.std(1).round(3)} vs {old_db.std(1).round(3)} dB, "
          f"P(< T_s) {lost_new.round(3)} vs {lost_old.round(3)}")


def test_levels_boundaries_count_and_monotonic():
    levels = SinrLevels.from_radio(RADIO)
    t = 10.0 ** (-3.0 / 10.0)
    assert levels.count == 6
    assert levels.edges_linear == pytest.approx((t, t + 0.1, 1.0, 10 ** 0.3, 10 ** 0.6))
    assert levels.edges_db[0] == pytest.approx(-3.0)
    assert np.all(np.diff(levels.edges_db) > 0)
    q = levels.quantise
    eps = 1e-9
    assert q(np.array(t - eps)) == DISCONNECTED
    assert q(np.array(t)) == MARGINAL                  # SINR == T_s counts as connected
    assert q(np.array(t + 0.1 - eps)) == MARGINAL
    assert q(np.array(t + 0.1)) == 2
    assert q(np.array(1.0 - eps)) == 2 and q(np.array(1.0)) == 3
    assert q(np.array(10 ** 0.3)) == 4 and q(np.array(10 ** 0.6)) == 5
    assert q(np.array(1e6)) == 5 and q(np.array(0.0)) == 0
    sweep = np.geomspace(1e-4, 1e3, 5000)
    lv = q(sweep)
    assert np.all(np.diff(lv) >= 0) and set(lv.tolist()) == set(range(levels.count))
    assert lv.dtype == np.int64


def test_levels_drop_edges_inside_a_wide_margin():
    # T_s + margin = 0.501 + 0.6 = 1.10 > 1 (0 dB): the 0 dB edge disappears.
    levels = SinrLevels.from_radio(dataclasses.replace(RADIO, margin_linear=0.6))
    assert levels.count == 5
    assert levels.edges_linear[1] == pytest.approx(10 ** -0.3 + 0.6)
    assert np.all(np.diff(levels.edges_linear) > 0)
