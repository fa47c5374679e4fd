"""The paper's radio model (Section II): GBS and UAV antenna gains, path loss, SINR, measured SINR.

All functions are vectorised: positions have shape (..., 2) in the ``map`` frame, GBS positions
(K, 2). Linear units throughout unless a name ends in ``_db``.

Reading of the GBS gain formula: the paper prints ``10^(-min(-1.2(...)^2, G_m/10))``, whose inner
minus sign would turn the attenuation into a gain. We read it as 3GPP TR 36.814 states it,
``G_B = 10^(-min(12((theta - theta_tilt)/theta_3dB)^2, G_m)/10)`` with
``theta = atan((H_B - H_V)/d)`` in degrees (positive below the horizon, so a UAV above the mast
sees a negative elevation and is served by the beam's upper edge).

Fading: a draw's power gain is one of 2^16 equally likely levels of a unit-mean exponential
(``gain_levels``), indexed by 16 random bits; the bits of UAV j at step k of the episode seeded s
sit at a fixed place of that episode's ``FadingStream``, so any process reproduces them.
"""

from __future__ import annotations

import numpy as np

from uav_msgs_py.scenario import RadioConfig, Scenario

FADING_BITS = 16
"""Random bits per fading draw: a gain is one of 2^16 equally likely levels (docs/radio.md)."""

UAV_BITS = 16
"""A block of a fading stream has room for 2^16 UAVs."""

BLOCK_STEPS = 8
"""Steps of one block of a fading stream: a batch reads each UAV's fading 8 steps at a time."""

SEED_MASK = 0xFFFFFFFFFFFF
FADING_SPAWN_KEY = 0xFAD
"""Spawn key that separates an episode's fading stream from the other streams of its seed."""

GROUP_ROWS = 256
"""UAVs measured together: their fading draws (about 2.4 kB each) stay in the CPU cache."""


def gain_levels(bits: int = FADING_BITS) -> np.ndarray:
    """The 2^bits equally likely values (float32) of a unit-mean exponential power gain.

    Level i is the mean of Exp(1) over its quantile bin [-ln(1 - i/n), -ln(1 - (i+1)/n)), n = 2^bits:
    with c = n - i, 1 + ln n - ln c + (c - 1) ln(1 - 1/c); so E[gain] = 1 exactly, and the levels
    differ from Exp(1) only inside bins of probability 1/n.
    """
    n = 1 << bits
    c = n - np.arange(n, dtype=float)
    inside = np.where(c > 1, (c - 1) * np.log1p(-1.0 / np.maximum(c, 2.0)), 0.0)
    return (1.0 + np.log(n) - np.log(c) + inside).astype(np.float32)


GAIN_LEVELS = gain_levels()


class FadingStream:
    """The fading bits of one episode (or ROS run): a PCG64DXSM stream seeded by the episode seed alone.

    Block (k // BLOCK_STEPS, j) holds UAV j's words at the BLOCK_STEPS steps from
    BLOCK_STEPS * (k // BLOCK_STEPS); blocks lie in the order (block of steps, UAV), so the
    blocks of consecutive UAVs are contiguous. PCG64DXSM jumps ahead in O(log) time, so reading any
    place costs about the same; a read behind the last one restarts from the origin.
    """

    def __init__(self, seed: int, words_per_uav: int):
        seq = np.random.SeedSequence(seed & SEED_MASK, spawn_key=(FADING_SPAWN_KEY,))
        self._bits = np.random.PCG64DXSM(seq)
        self._origin = self._bits.state
        self._words = words_per_uav
        self._at = 0  # words drawn from the origin so far

    def blocks(self, step: int, first: int, count: int) -> np.ndarray:
        """The words (count, BLOCK_STEPS, words_per_uav) of UAVs first .. first + count - 1 in
        the block of steps holding ``step``."""
        return self._read(self._place(step - step % BLOCK_STEPS, first), count * BLOCK_STEPS
                          ).reshape(count, BLOCK_STEPS, self._words)

    def words(self, step: int, uav: int) -> np.ndarray:
        """The words (1, words_per_uav) of UAV ``uav`` at ``step``: its row of ``blocks``."""
        return self._read(self._place(step, uav), 1).reshape(1, self._words)

    def _place(self, step: int, uav: int) -> int:
        if step < 0 or not 0 <= uav < 1 << UAV_BITS:
            raise ValueError(f"no fading for step {step}, UAV {uav}")
        block = ((step // BLOCK_STEPS) << UAV_BITS) + uav
        return (block * BLOCK_STEPS + step % BLOCK_STEPS) * self._words

    def _read(self, start: int, rows: int) -> np.ndarray:
        if start < self._at:
            self._bits.state = self._origin
            self._at = 0
        self._bits.advance(start - self._at)
        self._at = start + rows * self._words
        return self._bits.random_raw(rows * self._words)


class BatchFading:
    """The fading streams of a batch of B episodes x J UAVs, and the words of its current block of
    steps for the UAVs that asked (one read per episode and block)."""

    def __init__(self, seeds: list[int], agents: int, words_per_uav: int):
        self.streams = [FadingStream(int(seed), words_per_uav) for seed in seeds]
        self._block = -1
        self._words = np.empty((len(seeds), agents, BLOCK_STEPS, words_per_uav), dtype=np.uint64)
        self._held = np.zeros((len(seeds), agents), dtype=bool)

    def words(self, step: int, which: np.ndarray) -> np.ndarray:
        """The words (M, words_per_uav) of the UAVs ``which`` (B, J) at ``step``, row-major."""
        if step // BLOCK_STEPS != self._block:
            self._block = step // BLOCK_STEPS
            self._held[:] = False
        missing = which & ~self._held
        agents = which.shape[1]
        first = np.argmax(missing, axis=1)
        stop = agents - np.argmax(missing[:, ::-1], axis=1)
        for b in np.flatnonzero(missing.any(axis=1)).tolist():
            lo, hi = int(first[b]), int(stop[b])
            self._words[b, lo:hi] = self.streams[b].blocks(step, lo, hi - lo)
            self._held[b, lo:hi] = True
        return self._words[:, :, step % BLOCK_STEPS][which]


def elevation_deg(horizontal_m: np.ndarray, gbs_height_m: float | np.ndarray,
                  uav_height_m: float) -> np.ndarray:
    """theta = atan((H_B - H_V)/d) in degrees, as the GBS antenna sees the UAV."""
    return np.degrees(np.arctan2(gbs_height_m - uav_height_m, horizontal_m))


def gbs_gain(horizontal_m: np.ndarray, radio: RadioConfig, uav_height_m: float,
             gbs_height_m: float | np.ndarray | None = None,
             tilt_deg: float | np.ndarray | None = None) -> np.ndarray:
    """Linear vertical gain G_B(d) of a down-tilted GBS antenna (3GPP TR 36.814).

    ``gbs_height_m`` and ``tilt_deg`` (K,) give each GBS its own mast and tilt, broadcasting over
    the last axis of ``horizontal_m``; None takes the radio's."""
    height = radio.gbs_height_m if gbs_height_m is None else gbs_height_m
    tilt = radio.tilt_deg if tilt_deg is None else tilt_deg
    theta = elevation_deg(horizontal_m, height, uav_height_m)
    attenuation_db = np.minimum(12.0 * ((theta - tilt) / radio.beamwidth_3db_deg) ** 2,
                                radio.max_attenuation_db)
    return 10.0 ** (-attenuation_db / 10.0)


def uav_gain(horizontal_m: np.ndarray, gbs_height_m: float | np.ndarray,
             uav_height_m: float) -> np.ndarray:
    """Linear UAV antenna gain G_V(d) = sin(elevation) = |H_V - H_B| / sqrt(d^2 + (H_V - H_B)^2)."""
    dh = np.abs(uav_height_m - gbs_height_m)
    return dh / np.sqrt(horizontal_m ** 2 + dh ** 2)


def path_loss(horizontal_m: np.ndarray, gbs_height_m: float | np.ndarray, uav_height_m: float,
              exponent: float) -> np.ndarray:
    """Linear path loss L(d) = (d^2 + (H_B - H_V)^2)^(alpha/2)."""
    return (horizontal_m ** 2 + (gbs_height_m - uav_height_m) ** 2) ** (exponent / 2.0)


def horizontal_distances(positions: np.ndarray, gbs_xy: np.ndarray) -> np.ndarray:
    """Horizontal distances (..., K) from UAV positions (..., 2) to GBSs (K, 2) or (..., K, 2)."""
    dx = positions[..., None, 0] - gbs_xy[..., 0]
    dy = positions[..., None, 1] - gbs_xy[..., 1]
    return np.sqrt(dx * dx + dy * dy)


def received_power(positions: np.ndarray, gbs_xy: np.ndarray, radio: RadioConfig,
                   uav_height_m: float, gbs_height_m: np.ndarray | None = None,
                   tilt_deg: np.ndarray | None = None) -> np.ndarray:
    """Mean received power (..., K) in watts: P_k G_B(d) G_V(d) / L(d), no small-scale fading.

    Per-GBS ``gbs_height_m`` / ``tilt_deg`` (K,) override the radio's single mast and tilt."""
    d = horizontal_distances(positions, gbs_xy)
    height = radio.gbs_height_m if gbs_height_m is None else gbs_height_m
    return (radio.tx_power_w * gbs_gain(d, radio, uav_height_m, height, tilt_deg)
            * uav_gain(d, height, uav_height_m)
            / path_loss(d, height, uav_height_m, radio.pathloss_exponent))


def sinr_per_gbs(power: np.ndarray, noise_w: float) -> np.ndarray:
    """SINR (..., K) of eq. (Eq:SINR) to each GBS, the others interfering."""
    total = power.sum(axis=-1, keepdims=True)
    return power / (noise_w + total - power)


def serving_sinr(power: np.ndarray, noise_w: float) -> tuple[np.ndarray, np.ndarray]:
    """No-fading SINR to the best GBS and its index: the paper's optimal association a*."""
    sinr = sinr_per_gbs(power, noise_w)
    best = np.argmax(sinr, axis=-1)
    return np.take_along_axis(sinr, best[..., None], axis=-1)[..., 0], best


class RadioModel:
    """The radio world of one scenario: which GBSs serve, and the SINR a UAV sees where.

    ``sinr`` is the deterministic SINR of eq. (Eq:SINR) (used by the coverage map, by the
    generator's winnability check and by the antenna-aware policy). ``measure`` is what a UAV
    measures: the mean of N_m instantaneous SINRs under Rayleigh fading (used by the simulator's
    disconnection check and as the SINR-prediction network's training labels). By Jensen's
    inequality the measured mean sits above the no-fading SINR; docs/radio.md quantifies the gap.
    """

    def __init__(self, scenario: Scenario, altitude_m: float | None = None):
        self.radio = scenario.radio
        self.altitude_m = scenario.uav.altitude_m if altitude_m is None else altitude_m
        self.gbs_xy = scenario.active_gbs_xy
        uniform = scenario.gbs_height_m is None and scenario.gbs_tilt_deg is None
        self.gbs_height_m = None if uniform else scenario.active_gbs_height_m
        self.gbs_tilt_deg = None if uniform else scenario.active_gbs_tilt_deg
        self.noise_w = scenario.radio.noise_power_w
        self.threshold = scenario.radio.sinr_threshold_linear
        draws = scenario.radio.measurements * len(self.gbs_xy)
        self.words_per_uav = -(-draws * FADING_BITS // 64)
        self._stream: FadingStream | None = None  # measure_uav's, for the seed it was last asked
        self._stream_seed: int | None = None

    def power(self, positions: np.ndarray) -> np.ndarray:
        """Mean received power (..., K_on) from every active GBS."""
        return received_power(np.asarray(positions, dtype=float), self.gbs_xy, self.radio,
                              self.altitude_m, self.gbs_height_m, self.gbs_tilt_deg)

    def sinr(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """No-fading SINR (linear) to the serving GBS, and the serving GBS's active index."""
        return serving_sinr(self.power(positions), self.noise_w)

    def measure(self, positions: np.ndarray, rng: np.random.Generator,
                draws: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Measured SINR (linear) and serving GBS at each position: mean of N_m faded SINRs.

        The UAV is served by the GBS of largest SINR (equivalently of largest mean received
        power); each draw gives every link an independent unit-mean exponential power gain.
        """
        n = self.radio.measurements if draws is None else draws
        power = self.power(positions)
        flat = power.reshape(-1, power.shape[-1])
        words = rng.bit_generator.random_raw((len(flat), -(-n * flat.shape[1] * FADING_BITS // 64)))
        sinr, serving = self._faded_mean(flat, words, n)
        return sinr.reshape(power.shape[:-1]), serving.reshape(power.shape[:-1])

    def fading(self, seeds: list[int], agents: int) -> BatchFading:
        """The fading of a batch of episodes (made once per batch: seeding costs tens of µs each)."""
        return BatchFading(seeds, agents, self.words_per_uav)

    def measure_episodes(self, positions: np.ndarray, fading: BatchFading, step: int,
                         which: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured SINR and serving GBS (M,) of the UAVs ``which`` (B, J) of a batch (B, J, 2).

        In row-major order of ``which``. UAV j of episode b draws from its place (step, j) of the
        episode's ``FadingStream``, so any process that knows the seed, step and index (the
        cellular node, ``measure_uav``) reproduces exactly the same measurement.
        """
        words = fading.words(step, which)
        power = self.power(positions[which])
        n = self.radio.measurements
        parts = [self._faded_mean(power[i:i + GROUP_ROWS], words[i:i + GROUP_ROWS], n)
                 for i in range(0, len(words), GROUP_ROWS)]
        if not parts:
            return np.empty(0), np.empty(0, dtype=np.int64)
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])

    def measure_uav(self, position: np.ndarray, seed: int, step: int, index: int) -> tuple[float, int]:
        """UAV ``index``'s entry of ``measure_episodes`` for one episode, from its own position only."""
        sinr, serving = self.measure_uavs(np.asarray(position, dtype=float)[None], seed, step, [index])
        return float(sinr[0]), int(serving[0])

    def measure_uavs(self, positions: np.ndarray, seed: int, step: int,
                     indices: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """``measure_uav`` of several UAVs (positions (M, 2), their indices) of one episode at one
        step in one pass (each row is what it measures alone; ascending indices read the fading
        stream forward only)."""
        if seed != self._stream_seed:  # one stream per seed, not per call (its set-up dominated)
            self._stream, self._stream_seed = FadingStream(seed, self.words_per_uav), seed
        words = np.concatenate([self._stream.words(step, int(j)) for j in indices])
        power = self.power(np.asarray(positions, dtype=float).reshape(-1, 2))
        return self._faded_mean(power, words, self.radio.measurements)

    def _faded_mean(self, power: np.ndarray, words: np.ndarray,
                    draws: int) -> tuple[np.ndarray, np.ndarray]:
        """Mean over ``draws`` of the faded SINR to the strongest-on-average GBS, per row of power (M, K).

        Row m's gains come from its words (M, W) uint64 alone, read as little-endian 16-bit level
        indices, draw after draw, GBS after GBS; every operation is row-wise, so a row gives the same
        result whichever batch it is measured in.
        """
        rows, k = power.shape
        index = words.astype("<u8", copy=False).view("<u2")[:, :draws * k]
        gain = np.take(GAIN_LEVELS, index, mode="clip").reshape(rows, draws, k)
        serving = np.argmax(power, axis=-1)
        every = np.arange(rows)
        power32 = power.astype(np.float32)
        signal = gain[every, :, serving] * power32[every, serving][:, None]
        power32[every, serving] = 0.0
        interference = np.matmul(gain, power32[:, :, None])[..., 0]
        sinr = (signal / (np.float32(self.noise_w) + interference)).astype(np.float64)
        return sinr.sum(axis=1) / draws, serving

    def expected_measurement(self, positions: np.ndarray, nodes: int = 4000) -> np.ndarray:
        """E[instantaneous SINR] under Rayleigh fading, the limit of ``measure`` as N_m grows.

        E[S h0 / (N + sum_k I_k h_k)] = S * integral_0^inf exp(-sN) prod_k 1/(1 + s I_k) ds,
        evaluated by the trapezoid rule on a log-spaced grid.
        """
        power = self.power(positions)
        serving = np.argmax(power, axis=-1)
        signal = np.take_along_axis(power, serving[..., None], axis=-1)
        interferers = power.copy()
        np.put_along_axis(interferers, serving[..., None], 0.0, axis=-1)
        s = np.geomspace(1e-6 / self.noise_w, 1e4 / self.noise_w, nodes)
        s = np.concatenate([[0.0], s])
        log_terms = (-s * self.noise_w)[:, None] - np.log1p(s[:, None, None] * interferers.reshape(
            -1, power.shape[-1])[None]).sum(axis=-1)
        integrand = np.exp(log_terms)
        integral = np.trapezoid(integrand, s, axis=0)
        return (signal.reshape(-1) * integral).reshape(serving.shape)


def to_db(linear: np.ndarray) -> np.ndarray:
    """10 log10 of a linear power ratio."""
    return 10.0 * np.log10(linear)
