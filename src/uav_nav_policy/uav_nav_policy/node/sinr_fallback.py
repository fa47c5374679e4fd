"""Whether a UAV decides on its SINR prediction because no measurement came (pure): said once per
outage, and at start-up only once ``sinr_timeout_s`` of the mission passed without any, since the
first measurement is on its way while the first decisions are made."""

from __future__ import annotations


class SinrFallback:
    """The fallback to the SINR prediction of one UAV's decisions, and when it was said."""

    def __init__(self, topic: str, timeout_s: float):
        self.topic, self.timeout_s = topic, timeout_s
        self.active = False
        self.first_stamp: float | None = None  # the mission's first decided stamp

    def decided(self, stamp_s: float, measured: bool, ever_measured: bool) -> tuple[str, str] | None:
        """A decision at ``stamp_s`` with or without a measurement for it; the (level, line) to
        log when the fallback starts or ends, else None."""
        if self.first_stamp is None:
            self.first_stamp = stamp_s
        if measured:
            if not self.active:
                return None
            self.active = False
            return "info", f"SINR measurements on {self.topic} are back"
        starting = not ever_measured and stamp_s - self.first_stamp <= self.timeout_s
        if self.active or starting:
            return None
        self.active = True
        return "warning", (f"no SINR measurement on {self.topic} for t = {stamp_s:.2f} s: "
                           "falling back to the SINR prediction")

    def reset(self) -> None:
        """A new mission: its first stamp is still to come (an outage already said stays said)."""
        self.first_stamp = None
