"""What a policy core decides from, shared with the container that batches its decisions (pure):
why an odometry was refused, a stamp ready to decide, observations built for several ready
stamps in one call, and the start-up warm-up decision."""

from __future__ import annotations

from enum import Enum
from typing import Callable, NamedTuple, Protocol

from uav_msgs_py.observation import Observation, split_rows
from uav_nav_policy.node.batch_decider import decide_together
from uav_nav_policy.node.decider import Decider
from uav_nav_policy.node.fleet_view import ViewSnapshot


class Refused(Enum):
    """Why an odometry message was not taken."""

    BAD = "bad"                # untrustworthy: the own UAV holds
    NO_ORIGIN = "no origin"    # posed in a frame whose latched origin has not arrived yet


class Ready(NamedTuple):
    """A stamp ready to decide: what its observation is built from, frozen when it became ready,
    and when its own odometry arrived (monotonic s)."""

    stamp_s: float
    snapshot: ViewSnapshot
    since: float


class Observer(Protocol):
    """What builds a UAV's observations and decides them (a PolicyCore)."""

    decider: Decider

    def observe(self, snapshots: list[ViewSnapshot]) -> Observation: ...

    def cannot_observe(self, stamp_s: float, exc: Exception) -> None: ...

    def warm_up_snapshot(self) -> ViewSnapshot: ...


def observe_rows(entries: list[tuple[Observer, Ready]]) -> list[Observation | None]:
    """Each entry's (1, 1) observation, several built in one call (entries of nodes with equal
    ``observation_key``); if that fails, one by one, and an entry whose own fails gets None (its
    node holds, reported)."""
    if len(entries) > 1:
        try:
            return split_rows(entries[0][0].observe([ready.snapshot for _, ready in entries]))
        except Exception:  # noqa: BLE001 - find the rows that fail alone
            pass
    out: list[Observation | None] = []
    for node, ready in entries:
        try:
            out.append(node.observe([ready.snapshot]))
        except Exception as exc:  # noqa: BLE001 - nothing the node was told may kill it
            node.cannot_observe(ready.stamp_s, exc)
            out.append(None)
    return out


def warm_up(nodes: list[Observer], report: Callable[[str], None]) -> None:
    """One throw-away decision of these UAVs together (one node's alone, or a container's hosted
    ones batched), then a reset (a failure is only ``report``-ed): the first call into torch or RVO2, and the first batched call of
    a container's size, are far slower than the others and would make the first command late."""
    try:
        observation = nodes[0].observe([node.warm_up_snapshot() for node in nodes])
        commands = decide_together([node.decider for node in nodes], split_rows(observation))
    except Exception as exc:  # noqa: BLE001 - only a slower first command is at stake
        commands = [exc]
    failed = next((c for c in commands if isinstance(c, Exception)), None)
    if failed is not None:
        report(f"warm-up decision failed: {failed}")
    for node in nodes:
        node.decider.reset()
