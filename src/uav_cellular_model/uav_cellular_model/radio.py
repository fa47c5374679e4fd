"""The paper's radio model (Section II): GBS and UAV antenna gains, path loss, SINR, measured SINR.

All functions are vectorised: positions have shape (..., 2) in the ``map`` frame, GBS positions
(K, 2). Linear units throughout unless a name ends in ``_db``.

Reading of the GBS gain formula: the paper prints ``10^(-min(-1.2(...)^2, G_m/10))``, whose inner
minus sign would turn the attenuation into a gain. We read it as 3GPP TR 36.814 states it,
``G_B = 10^(-min(12((theta - theta_tilt)/theta_3dB)^2, G_m)/10)`` with
``theta = atan((H_B - H_V)/d)`` in degrees (positive below the horizon, so a UAV above the mast
sees a negative elevation and is served by the beam's upper edge).
"""

from __future__ import annotations

import numpy as np

from uav_msgs_py.scenario import RadioConfig, Scenario


def elevation_deg(horizontal_m: np.ndarray, gbs_height_m: float, uav_height_m: float) -> np.ndarray:
    """theta = atan((H_B - H_V)/d) in degrees, as the GBS antenna sees the UAV."""
    return np.degrees(np.arctan2(gbs_height_m - uav_height_m, horizontal_m))


def gbs_gain(horizontal_m: np.ndarray, radio: RadioConfig, uav_height_m: float) -> np.ndarray:
    """Linear vertical gain G_B(d) of a down-tilted GBS antenna (3GPP TR 36.814)."""
    theta = elevation_deg(horizontal_m, radio.gbs_height_m, uav_height_m)
    attenuation_db = np.minimum(12.0 * ((theta - radio.tilt_deg) / radio.beamwidth_3db_deg) ** 2,
                                radio.max_attenuation_db)
    return 10.0 ** (-attenuation_db / 10.0)


def uav_gain(horizontal_m: np.ndarray, gbs_height_m: float, uav_height_m: float) -> np.ndarray:
    """Linear UAV antenna gain G_V(d) = sin(elevation) = |H_V - H_B| / sqrt(d^2 + (H_V - H_B)^2)."""
    dh = abs(uav_height_m - gbs_height_m)
    return dh / np.sqrt(horizontal_m ** 2 + dh ** 2)


def path_loss(horizontal_m: np.ndarray, gbs_height_m: float, uav_height_m: float,
              exponent: float) -> np.ndarray:
    """Linear path loss L(d) = (d^2 + (H_B - H_V)^2)^(alpha/2)."""
    return (horizontal_m ** 2 + (gbs_height_m - uav_height_m) ** 2) ** (exponent / 2.0)


def horizontal_distances(positions: np.ndarray, gbs_xy: np.ndarray) -> np.ndarray:
    """Horizontal distances (..., K) from UAV positions (..., 2) to GBSs (K, 2)."""
    diff = positions[..., None, :] - gbs_xy
    return np.sqrt(np.einsum("...i,...i->...", diff, diff))


def received_power(positions: np.ndarray, gbs_xy: np.ndarray, radio: RadioConfig,
                   uav_height_m: float) -> np.ndarray:
    """Mean received power (..., K) in watts: P_k G_B(d) G_V(d) / L(d), no small-scale fading."""
    d = horizontal_distances(positions, gbs_xy)
    return (radio.tx_power_w * gbs_gain(d, radio, uav_height_m)
            * uav_gain(d, radio.gbs_height_m, uav_height_m)
            / path_loss(d, radio.gbs_height_m, uav_height_m, radio.pathloss_exponent))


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
        self.noise_w = scenario.radio.noise_power_w
        self.threshold = scenario.radio.sinr_threshold_linear

    def power(self, positions: np.ndarray) -> np.ndarray:
        """Mean received power (..., K_on) from every active GBS."""
        return received_power(np.asarray(positions, dtype=float), self.gbs_xy, self.radio,
                              self.altitude_m)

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
        fading = np.empty((flat.shape[0], n, flat.shape[1]), dtype=np.float32)
        rng.standard_exponential(dtype=np.float32, out=fading)
        sinr, serving = self._faded_mean(flat, fading)
        return sinr.reshape(power.shape[:-1]), serving.reshape(power.shape[:-1])

    def measure_episodes(self, positions: np.ndarray, seeds: np.ndarray,
                         step: int) -> tuple[np.ndarray, np.ndarray]:
        """Measured SINR for every UAV of a batch (B, J, 2) at one step.

        Episode b draws its fading for all J UAVs, in UAV order, from a generator keyed by
        (seeds[b], step), so any process that knows the seed and step (the cellular node)
        reproduces exactly the same measurement.
        """
        batch, agents = positions.shape[:2]
        n, k = self.radio.measurements, len(self.gbs_xy)
        fading = np.empty((batch, agents * n * k), dtype=np.float32)
        for b in range(batch):
            measurement_rng(int(seeds[b]), step).standard_exponential(dtype=np.float32, out=fading[b])
        power = self.power(positions).reshape(batch * agents, k)
        sinr, serving = self._faded_mean(power, fading.reshape(batch * agents, n, k))
        return sinr.reshape(batch, agents), serving.reshape(batch, agents)

    def measure_uav(self, position: np.ndarray, seed: int, step: int, index: int) -> tuple[float, int]:
        """UAV ``index``'s entry of ``measure_episodes`` for one episode, from its own position only.

        The episode's generator fills the fading of UAV 0, 1, ... in order, so drawing
        ``index + 1`` blocks and keeping the last reproduces it exactly, whatever the other UAVs'
        positions (this is how the cellular node measures each UAV as its odometry arrives).
        """
        n, k = self.radio.measurements, len(self.gbs_xy)
        fading = np.empty((index + 1) * n * k, dtype=np.float32)
        measurement_rng(int(seed), step).standard_exponential(dtype=np.float32, out=fading)
        power = self.power(np.asarray(position, dtype=float)[None])
        sinr, serving = self._faded_mean(power, fading[index * n * k:].reshape(1, n, k))
        return float(sinr[0]), int(serving[0])

    def _faded_mean(self, power: np.ndarray, fading: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean over draws of the faded SINR to the strongest-on-average GBS, per row of power (M, K)."""
        serving = np.argmax(power, axis=-1)
        power32 = power.astype(np.float32)
        total = np.matmul(fading, power32[:, :, None])[..., 0]
        signal = np.take_along_axis(fading, serving[:, None, None], axis=2)[..., 0]
        signal *= np.take_along_axis(power32, serving[:, None], axis=1)
        sinr = (signal / (np.float32(self.noise_w) + total - signal)).mean(axis=1, dtype=np.float64)
        return sinr, serving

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


def measurement_rng(seed: int, step: int) -> np.random.Generator:
    """The fading generator of one episode (or ROS run) at one step: a pure function of both."""
    return np.random.default_rng((seed & 0xFFFFFFFFFFFF, step))


def to_db(linear: np.ndarray) -> np.ndarray:
    """10 log10 of a linear power ratio."""
    return 10.0 * np.log10(linear)
