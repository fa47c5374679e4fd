"""What an RL agent sees and does in the environments: one UAV's observation as a flat Box
vector, and its action as a world-frame velocity in units of v_max (Box [-1, 1]^2, as
stable-baselines3 and most libraries expect) or one of the paper's discrete actions. The world
applies its own limits to every command (speed, turn rate).

Observation vector (float32), in this order (world frame, SI units; REP-103 ENU):

- own (10): x, y, vx, vy, heading (rad), goal_x - x, goal_y - y, v_max, radius, last measured
  SINR in dB (clipped to +-SINR_CLIP_DB; -SINR_CLIP_DB before the first measurement);
- J_n neighbours (6 each, nearest first): dx, dy, vx, vy, radius, present (0/1; empty slots
  are all zero);
- K_n GBSs (2 each, nearest first): dx, dy.

It is exactly what the policy node observes (``uav_msgs_py.observation``): nobody's
destination but its own, no antenna parameters, no future.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from uav_msgs_py.observation import Observation
from uav_msgs_py.scenario import Scenario
from uav_nav_policy.policies.actions import ActionSpace

OWN_FIELDS = ("x", "y", "vx", "vy", "heading", "goal_dx", "goal_dy", "max_speed", "radius", "sinr_db")
"""The own part of the vector, in order (``goal_d*``: destination minus position)."""
OWN_SIZE = len(OWN_FIELDS)
NEIGHBOUR_SIZE = 6
GBS_SIZE = 2
SINR_CLIP_DB = 60.0
ACTIONS = ("continuous", "discrete")
DISCRETE_SPEEDS, DISCRETE_HEADINGS = 5, 9
"""The paper's action set as the navigator builds it: 5 speeds x 9 headings, and stop."""


class Encoding:
    """The observation and action spaces of one UAV in one scenario, and the conversions."""

    def __init__(self, scenario: Scenario, action: str = "continuous"):
        if action not in ACTIONS:
            raise ValueError(f"action must be one of {', '.join(ACTIONS)}, got {action!r}")
        self.scenario, self.action = scenario, action
        uav, area = scenario.uav, scenario.area
        self.neighbours, self.gbs = uav.observed_neighbours, scenario.radio.observed_gbs
        span = float(np.hypot(area.x_max - area.x_min, area.y_max - area.y_min))
        far = max(abs(area.x_min), abs(area.x_max), abs(area.y_min), abs(area.y_max)) + span
        v, r = 2.0 * uav.max_speed_mps, 10.0 * uav.radius_m
        own = [far, far, v, v, np.pi, span, span, v, r, SINR_CLIP_DB]
        high = np.array(own + [span, span, v, v, r, 1.0] * self.neighbours + [span + far] * 2 * self.gbs,
                        dtype=np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.discrete = ActionSpace.build(np.radians(uav.max_turn_rate_dps) * scenario.timing.step_s,
                                          DISCRETE_SPEEDS, DISCRETE_HEADINGS)
        if action == "discrete":
            self.action_space: spaces.Space = spaces.Discrete(self.discrete.size)
        else:
            self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

    @property
    def size(self) -> int:
        return OWN_SIZE + NEIGHBOUR_SIZE * self.neighbours + GBS_SIZE * self.gbs

    def observe_all(self, obs: Observation) -> np.ndarray:
        """The vectors (B, J, size) of every UAV in every episode row of a batched observation."""
        p = obs.position
        sinr = np.where(np.isfinite(obs.sinr_db), np.clip(obs.sinr_db, -SINR_CLIP_DB, SINR_CLIP_DB),
                        -SINR_CLIP_DB)
        own = np.concatenate([p, obs.velocity, obs.heading[..., None], obs.goal - p,
                              obs.max_speed[..., None], obs.radius[..., None], sinr[..., None]], axis=-1)
        mask = obs.neighbour_mask[..., None]
        nb = np.concatenate([obs.neighbour_position - p[:, :, None], obs.neighbour_velocity,
                             obs.neighbour_radius[..., None], np.ones_like(mask, dtype=float)], axis=-1)
        nb = np.where(mask, nb, 0.0)
        gbs = obs.gbs_position - p[:, :, None]
        batch, agents = obs.shape
        out = np.concatenate([own, nb.reshape(batch, agents, -1), gbs.reshape(batch, agents, -1)],
                             axis=-1).astype(np.float32)
        return np.clip(out, self.observation_space.low, self.observation_space.high)

    def observe(self, obs: Observation, row: int, uav: int) -> np.ndarray:
        """The vector of UAV ``uav`` in episode row ``row`` of a batched observation."""
        return self.observe_all(obs)[row, uav]

    def command(self, action, obs: Observation, row: int, uav: int) -> np.ndarray:
        """The world-frame velocity command (2,) an action asks for."""
        return self.command_all(np.asarray(action)[None, None], obs.heading[row:row + 1, uav:uav + 1],
                                obs.max_speed[row:row + 1, uav:uav + 1])[0, 0]

    def command_all(self, actions: np.ndarray, heading: np.ndarray, max_speed: np.ndarray) -> np.ndarray:
        """Velocity commands (B, J, 2) for actions (B, J[, 2]) of UAVs with these headings and
        speed limits (B, J)."""
        if self.action == "discrete":
            velocity, _ = self.discrete.candidates(heading, max_speed)             # (B, J, A, 2)
            chosen = np.asarray(actions, dtype=int).reshape(*heading.shape, 1, 1)
            return np.take_along_axis(velocity, chosen, axis=-2)[..., 0, :]
        return np.asarray(actions, dtype=float).reshape(*heading.shape, 2) * max_speed[..., None]
