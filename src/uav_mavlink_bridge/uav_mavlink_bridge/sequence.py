"""The arm-and-take-off sequence, pure (no rclpy, no sockets): what to send and when.

PX4 (as its ROS 2 offboard example): pre-arm checks, stream set-points for ``WARMUP_S`` (PX4
refuses OFFBOARD without a live stream), switch to OFFBOARD, arm; the bridge's altitude hold
then climbs to the take-off altitude in OFFBOARD. ArduPilot Copter: pre-arm checks, GUIDED, arm,
MAV_CMD_NAV_TAKEOFF to the take-off height; the bridge pauses its set-points during that climb
(a velocity set-point ends a Copter take-off). Each request is repeated every ``RETRY_S`` until
the HEARTBEAT (or, for the take-off, the COMMAND_ACK) shows it took, at most ``TRIES`` times.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from uav_mavlink_bridge import modes

WARMUP_S = 1.0
RETRY_S = 1.0
TRIES = 5
PREARM_TIMEOUT_S = 30.0
CLIMB_TIMEOUT_S = 120.0

IDLE, PREARM, WARMUP, MODE, ARM, TAKEOFF, CLIMB, DONE, FAILED = (
    "idle", "pre-arm checks", "set-point warm-up", "mode change", "arming", "take-off", "climb",
    "done", "failed")


@dataclass(frozen=True)
class Action:
    """One request to the autopilot: ``mode`` (value: custom_mode), ``arm`` or ``takeoff`` (value:
    height above the local origin, m)."""

    kind: str
    value: float = 0.0


@dataclass(frozen=True)
class View:
    """What the sequence needs to know about the vehicle now."""

    prearm_failures: tuple[str, ...]
    armed: bool
    offboard: bool
    airborne: bool
    streaming_s: float  # how long set-points have been streaming, s


@dataclass
class ArmTakeoff:
    """The sequence's state; ``step`` says what to send now, ``events`` what to log."""

    autopilot: str
    takeoff_height: float
    state: str = IDLE
    since: float = 0.0
    last_sent: float | None = None
    tries: int = 0
    takeoff_acked: bool = False
    events: list = field(default_factory=list)

    @property
    def active(self) -> bool:
        return self.state not in (IDLE, DONE, FAILED)

    @property
    def pauses_setpoints(self) -> bool:
        """Copter's own take-off is flying: the bridge must not send velocity set-points."""
        return self.autopilot == modes.ARDUPILOT and self.state in (TAKEOFF, CLIMB)

    def start(self, now: float) -> str:
        """Begin (again); returns what happened, for the caller's reply."""
        if self.active:
            return f"already running ({self.state})"
        self._go(now, PREARM)
        return "started"

    def _go(self, now: float, state: str, why: str = "") -> None:
        self.state, self.since, self.last_sent, self.tries = state, now, None, 0
        self.events.append(f"arm and take-off: {state}" + (f": {why}" if why else ""))

    def _request(self, now: float, action: Action) -> list[Action]:
        """``action`` now if it is due (first time or after RETRY_S), failing after TRIES."""
        if self.last_sent is not None and now - self.last_sent < RETRY_S:
            return []
        if self.tries >= TRIES:
            self._go(now, FAILED, f"{self.state} not confirmed after {TRIES} requests")
            return []
        self.last_sent, self.tries = now, self.tries + 1
        return [action]

    def on_ack(self, command_is_takeoff: bool, accepted: bool, result_name: str) -> None:
        """A COMMAND_ACK for one of our requests."""
        if command_is_takeoff and self.state == TAKEOFF and accepted:
            self.takeoff_acked = True
        if not accepted and self.active:
            self.events.append(f"arm and take-off: {self.state}: autopilot answered {result_name}")

    def step(self, now: float, view: View) -> list[Action]:
        """The requests to send now."""
        px4 = self.autopilot == modes.PX4
        if self.state == PREARM:
            if view.airborne and view.armed and view.offboard:
                self._go(now, DONE, "already flying at the take-off altitude")
            elif not view.prearm_failures:
                self._go(now, WARMUP if px4 else MODE, "passed (HEARTBEAT, position stream, inside the geofence)")
            elif now - self.since > PREARM_TIMEOUT_S:
                self._go(now, FAILED, "pre-arm checks failing: " + "; ".join(view.prearm_failures))
        elif self.state == WARMUP:
            if view.streaming_s >= WARMUP_S:
                self._go(now, MODE)
        elif self.state == MODE:
            if view.offboard:
                self._go(now, CLIMB if px4 and view.armed else ARM)
            else:
                return self._request(now, Action("mode", modes.offboard_custom_mode(self.autopilot)))
        elif self.state == ARM:
            if view.armed:
                self.takeoff_acked = False
                self._go(now, CLIMB if px4 else TAKEOFF)
            else:
                return self._request(now, Action("arm"))
        elif self.state == TAKEOFF:
            if self.takeoff_acked:
                self._go(now, CLIMB)
            else:
                return self._request(now, Action("takeoff", self.takeoff_height))
        elif self.state == CLIMB:
            if view.airborne:
                self._go(now, DONE, f"at {self.takeoff_height:.1f} m above the origin; cmd_vel is flown")
            elif not (view.armed and view.offboard):
                self._go(now, FAILED, "the vehicle left " + ("OFFBOARD" if px4 else "GUIDED")
                         + " or disarmed during the climb")
            elif now - self.since > CLIMB_TIMEOUT_S:
                self._go(now, FAILED, f"take-off altitude not reached in {CLIMB_TIMEOUT_S:g} s")
        return []
