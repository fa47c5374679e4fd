"""The value of a joint state: the straight-line value, and the learned correction bounded below it.

V_sl(s) is the return of flying straight at the destination at v_max, alone and in perfect
coverage: the per-step cost for the n = (d_g - r)/(v_max Δt) steps it takes (continuous in the
position, so every metre closer counts), then the arrival reward, R_step (1 - γ^{nΔt})/(1 - γ^Δt) + R_arrival γ^{nΔt}. No flight does better, so
(as CADRL bounds its targets) it is an upper bound. Leaving out the per-step cost would make the
average correction clearly negative and every unfamiliar state (clipped to a zero correction)
look better than familiar ones. The value network learns only the correction V - V_sl, clipped to
[V_floor - V_sl, 0]: V_floor is the worst return a flight can collect (a collision or
disconnection after hovering for ever). A network whose output layer starts at zero is the
straight-line value exactly, so learning starts from a policy that already flies.
"""

from __future__ import annotations

import numpy as np

from uav_nav_policy.networks.features import D_GOAL, MAX_SPEED, RADIUS
from uav_nav_policy.networks.inference import forward
from uav_nav_policy.policies.reward import RewardConfig


def straight_line_value(rows: np.ndarray, reward: RewardConfig, step_s: float) -> np.ndarray:
    """V_sl of value-network rows (..., F): the return of a straight flight at v_max."""
    return straight_line_return(rows[..., D_GOAL], rows[..., MAX_SPEED], rows[..., RADIUS], reward, step_s)


def straight_line_return(d_goal: np.ndarray, speed: np.ndarray, radius: np.ndarray,
                         reward: RewardConfig, step_s: float) -> np.ndarray:
    """V_sl from the distance to the destination, v_max and the radius (arrays that broadcast)."""
    # np.maximum is what np.clip(x, low, None) runs, without its Python layers
    steps = np.maximum(d_goal - radius, 0.0) / (np.maximum(speed, 1e-6) * step_s)
    reach = reward.gamma_per_s ** (steps * step_s)
    discount = reward.gamma_per_s ** step_s
    return reward.per_step * (1.0 - reach) / (1.0 - discount) + reward.arrival * reach


def value_floor(reward: RewardConfig, step_s: float) -> float:
    """The lowest return: a collision or disconnection after the per-step cost for ever."""
    hover_for_ever = reward.per_step / (1.0 - reward.gamma_per_s ** step_s)
    return hover_for_ever + min(reward.collision, reward.disconnected)


def bounded_correction(target: np.ndarray, prior: np.ndarray, floor: float) -> np.ndarray:
    """The correction a value target asks for, clipped so that floor <= V <= V_sl."""
    return np.clip(target - prior, floor - prior, 0.0)


def state_value(rows: np.ndarray, network, reward: RewardConfig, step_s: float,
                inference: str = "numpy", prior: np.ndarray | None = None) -> np.ndarray:
    """V of value-network rows (..., F): V_sl + min(correction, 0), so a network output can only
    lower the straight-line value; ``network`` is a torch ``ValueNetwork`` or a ``FrozenNetwork``
    (None: V_sl alone), run by the ``inference`` backend (``inference.INFERENCE``). ``prior`` is
    V_sl where the caller has it in full precision (rows in float32), else read off the rows; it
    broadcasts against the rows' leading shape."""
    if prior is None:
        prior = straight_line_value(rows, reward, step_s)
    if network is None:
        return np.array(np.broadcast_to(prior, rows.shape[:-1]))
    correction = forward(network, rows.reshape(-1, rows.shape[-1]), inference)[:, 0]
    return prior + np.minimum(correction.reshape(rows.shape[:-1]).astype(float), 0.0)
