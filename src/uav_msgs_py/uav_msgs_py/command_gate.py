"""Who may command a UAV: the gate that passes ``cmd_vel`` only from the node the launch plan
names (no rclpy; the ROS side is ``command_inputs``).

A publisher is known by its GID; the ROS graph names the node that owns it. Commands from any
other node are refused and counted. A GID the graph cannot name yet (discovery of the node's
name can trail its first message) is held, newest message only, until the graph names it or
``resolve_timeout_s`` passes. Two publishers both named as the commander that take turns
within ``conflict_window_s`` (each commanded since the other began) is a conflict: one of them is
an impostor, and which one cannot be told, so both are refused (the UAV holds) until one stops.
A second one that starts while the first commanded within the window is refused, without a
conflict, until the first falls silent: a restarted node whose killed predecessor's publisher
is still in the graph commands once that one's window has passed. This is not authentication;
docs/security.md says what it is.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Generic, Iterable, TypeVar

Payload = TypeVar("Payload")

UNKNOWN_MARK = "_UNKNOWN_"
"""Fast DDS names a node it has not yet matched to a publisher ``_NODE_NAME_UNKNOWN_``."""

CONFLICT_MARK = "cmd_vel conflict:"
"""Starts the error line a node logs for a conflict; the launcher looks for it in the logs."""


def resolve_commander(name: str, namespace: str) -> str:
    """The fully qualified node name ``name`` means in ``namespace`` (``policy_node`` in ``/uav0``
    is ``/uav0/policy_node``; an absolute name stays as it is)."""
    if name.startswith("/"):
        return name
    return f"/{namespace.strip('/')}/{name}" if namespace.strip("/") else f"/{name}"


def commander_present(names: Iterable[str], commander: str) -> bool:
    """Whether the publishers' node ``names`` include ``commander`` (any name, when it is ``""``)."""
    names = list(names)
    return commander in names if commander else bool(names)


@dataclass
class CommandGate(Generic[Payload]):
    """Admits one UAV's commands from ``commander`` (a fully qualified node name; ``""``: any).

    ``lookup()`` returns the graph's GID -> node name map for the topic; it is asked again only
    when an unfamiliar GID shows up (at most every ``lookup_period_s`` while one stays unnamed).
    """

    commander: str
    lookup: Callable[[], dict[bytes, str]]
    clock: Callable[[], float] = time.monotonic
    resolve_timeout_s: float = 1.0
    conflict_window_s: float = 1.0
    lookup_period_s: float = 0.05
    on_refused: Callable[[str], None] = lambda name: None
    on_conflict: Callable[[str], None] = lambda text: None
    refused: dict[str, int] = field(default_factory=dict)
    conflicts: list[str] = field(default_factory=list)
    _names: dict[bytes, str] = field(default_factory=dict)
    _held: dict[bytes, tuple[float, Payload]] = field(default_factory=dict)
    _first_seen: dict[bytes, float] = field(default_factory=dict)
    _last_seen: dict[bytes, float] = field(default_factory=dict)
    _looked_up: float = float("-inf")

    def admit(self, gid: bytes, payload: Payload) -> Payload | None:
        """The payload if its publisher may command now; else None (refused, or held)."""
        if not self.commander:
            return payload
        name = self._name(gid)
        if name is None:
            first = self._held.get(gid, (self.clock(), payload))[0]
            self._held[gid] = (first, payload)
            return None
        return self._judge(gid, name, payload)

    def retry(self) -> list[Payload]:
        """Held messages whose publisher the graph now names as the commander (the others are
        refused once named, or after ``resolve_timeout_s`` unnamed)."""
        out = []
        for gid, (first, payload) in list(self._held.items()):
            name = self._name(gid)
            if name is None and self.clock() - first < self.resolve_timeout_s:
                continue
            del self._held[gid]
            passed = self._judge(gid, name or "an unnamed publisher", payload)
            if passed is not None:
                out.append(passed)
        return out

    def present(self) -> bool:
        """Whether the graph shows a publisher named as the commander (any, when none is named)."""
        names = self._learn()
        return commander_present(names.values(), self.commander)

    def _name(self, gid: bytes) -> str | None:
        name = self._names.get(gid)
        if name is None and self.clock() - self._looked_up >= self.lookup_period_s:
            self._looked_up = self.clock()
            self._learn()
            name = self._names.get(gid)
        return name

    def _learn(self) -> dict[bytes, str]:
        """Ask the graph; keep the names it knows. Returns everything it said."""
        names = self.lookup()
        self._names.update({g: n for g, n in names.items() if UNKNOWN_MARK not in n})
        return names

    def _judge(self, gid: bytes, name: str, payload: Payload) -> Payload | None:
        if name != self.commander:
            self.refused[name] = self.refused.get(name, 0) + 1
            self.on_refused(name)
            return None
        now = self.clock()
        began = self._first_seen.setdefault(gid, now)
        recent = {other: seen for other, seen in self._last_seen.items()
                  if other != gid and now - seen <= self.conflict_window_s}
        self._last_seen[gid] = now
        rivals = [other for other, seen in recent.items() if seen >= began]   # they take turns
        for other in rivals:
            first, second = sorted((other, gid))
            text = (f"two publishers named {self.commander} command at once "
                    f"(GIDs {first.hex()} and {second.hex()})")
            if text not in self.conflicts:
                self.conflicts.append(text)
                self.on_conflict(text)
        if rivals or recent:  # which one is the plan's cannot be told: the UAV holds until one stops
            name = (f"{self.commander} (one of {len(rivals) + 1} at once)" if rivals else
                    f"{self.commander} (a new one, while the one before commanded within "
                    f"{self.conflict_window_s:g} s)")
            self.refused[name] = self.refused.get(name, 0) + 1
            self.on_refused(name)
            return None
        return payload
