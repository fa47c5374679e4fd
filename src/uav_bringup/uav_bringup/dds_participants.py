"""A restarted node's own Fast DDS participant ID, so that it never takes its dead predecessor's
ports (no rclpy).

A process killed with SIGKILL never leaves the domain: the others keep its participant until its
lease runs out (20 s). Fast DDS gives a new process the lowest free participant ID, which is the
dead one's, so the restarted node listens on the ports the others still hold for the dead one,
and its subscriptions' first samples came 0.9-2.4 s after its start, against 0.13-0.23 s in most
starts with an ID of its own (docs/reliability.md). ``respawn_environment`` pins each restart to
an ID the run's first start did not take, each one used once.
"""

from __future__ import annotations

from pathlib import Path

MAX_PARTICIPANT_ID = 119
"""The highest ID whose ports (7400 + 250 d + 10 + 2 id, + 11 + 2 id) stay inside its domain's
block of 250, so a pinned restart never listens on another domain's ports."""
PROFILES_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


class ParticipantIds:
    """Participant IDs for restarts: from one past the IDs a run's ``first_start`` processes take
    (Fast DDS numbers them from 0) up to ``MAX_PARTICIPANT_ID``, each once, then round again."""

    def __init__(self, first_start: int):
        self.first = first_start
        self.given = 0

    def next(self) -> int | None:
        """The next restart's ID; None where the run's processes leave none free."""
        span = MAX_PARTICIPANT_ID + 1 - self.first
        if span <= 0:
            return None
        self.given += 1
        return self.first + (self.given - 1) % span


def pinned_profile(profile: Path, participant_id: int, out: Path) -> Path:
    """Write ``out``: the Fast DDS profile file ``profile`` with its default participant's ID
    set to ``participant_id`` (the file holds one ``<rtps>``, in that profile)."""
    text = profile.read_text()
    if text.count("<rtps>") != 1 or "<participantID>" in text:
        raise ValueError(f"{profile}: expected one <rtps> and no <participantID> to pin")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text.replace("<rtps>", f"<rtps>\n        <participantID>{participant_id}</participantID>"))
    return out


def respawn_environment(env: dict, profile: Path, ids: ParticipantIds, folder: Path, name: str) -> dict:
    """The environment a restart of child ``name`` starts with: ``env`` with the profile file
    pinned to the next free participant ID (written into ``folder``), where the children use the
    stack's own ``profile``; a caller's own profile file, or no ID left, keeps ``env``."""
    if env.get(PROFILES_VARIABLE) != str(profile):
        return env
    participant_id = ids.next()
    if participant_id is None:
        return env
    pinned = pinned_profile(profile, participant_id, folder / f"{name}_participant_{participant_id}.xml")
    return {**env, PROFILES_VARIABLE: str(pinned)}
