"""The own odometry's watchdog (pure, wall clock: the sim clock stops with the simulator): a
source silent for ``timeout_s`` while the UAV flies is gone until it speaks again."""

from __future__ import annotations


class OdometryWatchdog:
    """When the own odometry last arrived, and whether its silence has been declared."""

    def __init__(self, timeout_s: float):
        self.timeout_s = timeout_s
        self.last_wall: float | None = None
        self.lost = False

    @property
    def live(self) -> bool:
        """Odometry has arrived and has not gone silent since."""
        return self.last_wall is not None and not self.lost

    def arrived(self, wall_s: float) -> float | None:
        """Own odometry at ``wall_s``; the silence it ends, if it had been declared lost."""
        ended = wall_s - self.last_wall if self.lost else None
        self.last_wall, self.lost = wall_s, False
        return ended

    def check(self, wall_s: float, flying: bool) -> float | None:
        """The silence at ``wall_s`` the first time it exceeds the timeout while flying, else None."""
        if self.lost or self.last_wall is None or not flying:
            return None
        silent = wall_s - self.last_wall
        if silent <= self.timeout_s:
            return None
        self.lost = True
        return silent
