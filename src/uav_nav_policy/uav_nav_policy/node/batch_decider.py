"""Several UAVs' decisions in one batched policy call, as a policy container makes them (no rclpy).

The learned policies run (B episodes, J UAVs) rows at once. ``decide_together`` stacks the (1, 1)
observations of UAVs that run the same policy at the same step along B and runs them through one
of their policies with each UAV's own velocity-filter row swapped in (``StackedTrackers``: its
filterpy tracks, updated together), so each UAV still decides on its own observation with its own
filter: the commands deciding alone would give, computed in one call (for a single UAV too: the
stacked tracks take a tenth of filterpy's per-track calls). Other policies (orca, straight, a hold)
decide one by one.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from uav_msgs_py.observation import Observation, stack_rows
from uav_nav_policy.node.decider import Decider
from uav_nav_policy.policies.rltcw import Progress, RltcwPolicy, TrackerFilter
from uav_nav_policy.policies.tracker_batch import StackedTrackers
from uav_nav_policy.policies.velocity_filter import NeighbourTracker


def filter_row(decider: Decider) -> NeighbourTracker | None:
    """The decider's one neighbour tracker if its policy can be batched, else None."""
    policy = decider.policy
    if not isinstance(policy, RltcwPolicy) or policy.epsilon > 0:
        return None
    rows = getattr(policy, "filter", None)
    if isinstance(rows, TrackerFilter) and len(rows.trackers) == 1 and len(rows.trackers[0]) == 1:
        return rows.trackers[0][0]
    return None


def _alone(decider: Decider, obs: Observation) -> np.ndarray | Exception:
    try:
        return decider.act(obs)
    except Exception as exc:  # noqa: BLE001 - handed to the caller, which holds its UAV
        return exc


def _batched(deciders: Sequence[Decider], observations: Sequence[Observation]) -> list:
    """Commands (or exceptions) of several batchable deciders from one call of the first's policy."""
    engine = deciders[0].policy
    own, own_progress = engine.filter, engine.progress
    rows = [d.policy.progress for d in deciders]
    engine.filter = StackedTrackers([filter_row(d) for d in deciders], engine.filter_config)
    engine.progress = Progress.stacked(rows)
    try:
        stacked = observations[0] if len(observations) == 1 else stack_rows(observations)
        commands = np.asarray(engine.act(stacked), dtype=float)[:, 0]
    except Exception as exc:  # noqa: BLE001 - every UAV of the call holds, as alone it would
        return [exc] * len(deciders)
    finally:
        engine.progress.scatter(rows)
        engine.filter, engine.progress = own, own_progress
    out: list = []
    for decider, command in zip(deciders, commands):
        try:
            out.append(decider.checked(command))
        except FloatingPointError as exc:
            out.append(exc)
    return out


def decide_together(deciders: Sequence[Decider], observations: Sequence[Observation]) -> list:
    """Each decider's command (2,) for its own (1, 1) observation, or the exception it raised."""
    out: list = [None] * len(deciders)
    groups: dict[tuple, list[int]] = {}
    for i, (decider, obs) in enumerate(zip(deciders, observations)):
        if filter_row(decider) is None or obs.shape != (1, 1):
            out[i] = _alone(decider, obs)
            continue
        key = (decider.built, decider.scenario.name, decider.scenario.uav, decider.scenario.timing,
               decider.scenario.radio, obs.step, obs.time_s, obs.neighbour_id.shape,
               obs.gbs_position.shape)
        groups.setdefault(key, []).append(i)
    for members in groups.values():  # one UAV too: the stacked tracks beat filterpy's per-track calls
        commands = _batched([deciders[i] for i in members], [observations[i] for i in members])
        for i, command in zip(members, commands):
            out[i] = command
    return out
