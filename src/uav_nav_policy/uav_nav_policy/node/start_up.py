"""How long a (re)started node takes to command its UAV, and where the time went (pure): the
process age at each input's first arrival, said in one line with the first command."""

from __future__ import annotations


class StartUpLog:
    """The process age at each input's first arrival, until the first command."""

    def __init__(self):
        self.commanded = False
        self.first: dict[str, float] = {}

    def wants(self, what: str) -> bool:
        """Whether ``what`` arriving now would be noted: its first time, before the first command
        (so a node reads the process age, a /proc read, a few times in its life, not per message)."""
        return not self.commanded and what not in self.first

    def note(self, what: str, age_s: float) -> None:
        """``what`` arrived (or happened) ``age_s`` into the process; only its first time counts."""
        if self.wants(what):
            self.first[what] = age_s

    def first_command(self, namespace: str, age_s: float) -> str | None:
        """The line to log for the first command, sent ``age_s`` into the process (None after)."""
        if self.commanded:
            return None
        self.commanded = True
        inputs = ", ".join(f"{what} {age:.2f} s" for what, age in sorted(self.first.items(), key=lambda i: i[1]))
        return f"{namespace}: first decided command {age_s:.2f} s after the process started (first {inputs})"
