"""A recorded flight read back from a rosbag2 bag with rosbags alone (no rclpy, no live stack).

Decodes the topics with the contract's own decoders (``uav_msgs_py.incoming``, which read
rosbags' messages as they read ROS ones; encodings in docs/interfaces.md): per UAV its odometry
track (one sample per stamp: lockstep re-sends are dropped), goal and measured SINR, every
``/world/outcomes`` message (by stamp), the GBSs and the coverage grid.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import ReaderError

from uav_flight_data.typestore import STORE
from uav_msgs_py import frames, incoming, outgoing, topics
from uav_msgs_py.outcomes import OUTCOME_NAMES, Outcome, OutcomeRow
from uav_msgs_py.validation import BadMessage


class BagError(Exception):
    """A path that is not a readable bag."""


@dataclass
class Series:
    """Samples keyed by stamp (s): the first message of each stamp wins."""

    rows: dict[float, tuple] = field(default_factory=dict)

    def add(self, stamp: float, *values) -> None:
        self.rows.setdefault(stamp, values)

    def arrays(self, width: int) -> tuple[np.ndarray, np.ndarray]:
        """(stamps, values (n, width)) sorted by stamp."""
        stamps = np.array(sorted(self.rows), dtype=float)
        values = np.array([self.rows[t] for t in stamps], dtype=float).reshape(len(stamps), width)
        return stamps, values


@dataclass(frozen=True)
class Track:
    """One UAV: odometry (t, x, y, yaw, vx, vy in map) and SINR (t, dB, serving, threshold)."""

    uav: int
    t: np.ndarray
    xy: np.ndarray
    yaw: np.ndarray
    velocity: np.ndarray
    sinr_t: np.ndarray
    sinr_db: np.ndarray
    serving: np.ndarray
    threshold_db: float
    goal: np.ndarray | None

    def window(self, start_s: float, end_s: float) -> Track:
        """The samples stamped in [start_s, end_s) (one case of a loop run)."""
        o = (self.t >= start_s) & (self.t < end_s)
        s = (self.sinr_t >= start_s) & (self.sinr_t < end_s)
        return Track(self.uav, self.t[o], self.xy[o], self.yaw[o], self.velocity[o], self.sinr_t[s],
                     self.sinr_db[s], self.serving[s], self.threshold_db, self.goal)


@dataclass(frozen=True)
class Coverage:
    """The recorded ``/coverage`` grid: ``covered[row, col]``, rows along +y from (x0, y0)."""

    x0: float
    y0: float
    resolution: float
    covered: np.ndarray


@dataclass(frozen=True)
class Flight:
    path: Path
    tracks: dict[int, Track]
    outcome_log: list[tuple[float, dict[int, OutcomeRow]]]   # (stamp, table), by stamp
    gbs: np.ndarray
    coverage: Coverage | None
    duration_s: float          # bag time (receive clock) between its first and last message
    custom_data: dict[str, str]
    bad_messages: int          # messages the decoders refused


def sinr_reading(msg) -> tuple[incoming.SinrReading, float]:
    """A ``/<ns>/sinr`` message's reading and threshold T_s (dB): a ``uav_interfaces/SinrMeasurement``,
    or the ``diagnostic_msgs/DiagnosticArray`` that bags recorded before it carried (string
    key/values ``sinr_db``, ``serving_gbs``, ``threshold_db``)."""
    if hasattr(msg, "sinr_db"):
        return incoming.sinr_from_msg(msg), float(msg.threshold_db)
    try:
        values = {kv.key: kv.value for kv in msg.status[0].values}
        reading = incoming.SinrReading(incoming.from_stamp(msg.header.stamp), float(values["sinr_db"]),
                                          int(values["serving_gbs"]))
        return reading, float(values["threshold_db"])
    except (IndexError, KeyError, ValueError) as exc:
        raise BadMessage(f"sinr: missing or malformed value ({exc})") from None


def outcome_table(msg) -> dict[int, OutcomeRow]:
    """A ``/world/outcomes`` table: a ``uav_interfaces/FleetOutcomes``, or the
    ``diagnostic_msgs/DiagnosticArray`` that bags recorded before it carried (one status per
    UAV, ``name`` its namespace, string key/values ``outcome``, ``end_time_s``, ``straight_time_s``)."""
    if hasattr(msg, "uavs"):
        return incoming.outcomes_from_msg(msg)
    rows = {}
    for status in msg.status:
        index = topics.parse_uav_ns(status.name)
        values = {kv.key: kv.value for kv in status.values}
        outcome = values.get("outcome", status.message)
        if index is None or outcome not in OUTCOME_NAMES:
            raise BadMessage(f"outcomes: malformed status {status.name!r}: {outcome!r}")
        try:
            rows[index] = OutcomeRow(index, Outcome.from_label(outcome), float(values.get("end_time_s", "nan")),
                                     float(values.get("straight_time_s", "nan")))
        except ValueError as exc:
            raise BadMessage(f"outcomes: malformed time ({exc})") from None
    return rows


def read_flight(path: str | Path) -> Flight:
    """Everything ``uav-analyze`` needs from the bag at ``path`` (raises BagError)."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such file or directory")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        hint = ("; its recorder was killed? run: flight_recorder --reindex " + str(path)
                if any(path.glob("*.mcap")) else "")
        raise BagError(f"{path}: not a rosbag2 bag (no metadata.yaml{hint})")
    try:
        with AnyReader([path], default_typestore=STORE) as bag:
            return _decode(path, bag)
    except (AnyReaderError, ReaderError, OSError) as exc:
        raise BagError(f"{path}: not a readable rosbag2 bag ({exc})") from None


def _decode(path: Path, bag: AnyReader) -> Flight:
    odom: dict[int, Series] = {}
    sinr: dict[int, Series] = {}
    thresholds: dict[int, float] = {}
    goals: dict[int, np.ndarray] = {}
    origins: dict[str, tuple[float, float, float]] = {}
    outcome_log: list[tuple[float, dict[int, OutcomeRow]]] = []
    gbs = np.zeros((0, 2))
    coverage = None
    bad = 0
    # Origins first: a pose in <ns>/odom needs its origin, whatever the message order.
    order = sorted(bag.connections, key=lambda c: topics.parse_uav_topic(c.topic, topics.ODOM_ORIGIN) is None)
    for conn in order:
        uav = topics.parse_uav_topic(conn.topic)
        name = conn.topic.rsplit("/", 1)[-1]
        for _, _, raw in bag.messages(connections=[conn]):
            msg = bag.deserialize(raw, conn.msgtype)
            try:
                if uav is not None and name == topics.ODOM_ORIGIN:
                    frame, origin = incoming.odom_origin_from_msg(msg)
                    origins[frame] = origin
                elif uav is not None and name == topics.ODOM:
                    s = incoming.odometry_to_state(msg, topics.uav_ns(uav), origins)
                    odom.setdefault(uav, Series()).add(s.stamp_s, *s.position, s.yaw, *s.velocity)
                elif uav is not None and name == topics.SINR:
                    r, thresholds[uav] = sinr_reading(msg)
                    sinr.setdefault(uav, Series()).add(r.stamp_s, r.sinr_db, r.serving)
                elif uav is not None and name == topics.GOAL:
                    goals[uav] = incoming.goal_from_msg(msg)
                elif conn.topic == topics.OUTCOMES:
                    table = outcome_table(msg)
                    outcome_log.append((incoming.from_stamp(msg.header.stamp), table))
                elif conn.topic == topics.GBS:
                    gbs = incoming.gbs_from_msg(msg)
                elif conn.topic == topics.COVERAGE:
                    coverage = _coverage(msg)
            except (BadMessage, KeyError, ValueError):
                bad += 1
    tracks = {}
    for uav in sorted(set(odom) | set(sinr)):
        t, o = odom.get(uav, Series()).arrays(5)
        st, sv = sinr.get(uav, Series()).arrays(2)
        tracks[uav] = Track(uav, t, o[:, 0:2], o[:, 2], o[:, 3:5], st, sv[:, 0], sv[:, 1].astype(int),
                            thresholds.get(uav, float("nan")), goals.get(uav))
    outcome_log.sort(key=lambda entry: entry[0])
    return Flight(path, tracks, outcome_log, gbs, coverage, bag.duration / 1e9 if bag.message_count else 0.0,
                  _custom_data(path), bad)


def _coverage(msg) -> Coverage:
    info = msg.info
    if frames.normalise(msg.header.frame_id) != frames.MAP_FRAME:
        raise BadMessage(f"coverage: unknown frame {msg.header.frame_id!r}")
    data = np.asarray(msg.data, dtype=np.int16).reshape(info.height, info.width)
    return Coverage(info.origin.position.x, info.origin.position.y, info.resolution,
                    data == outgoing.COVERED)


def _custom_data(path: Path) -> dict[str, str]:
    """``custom_data`` of the bag's metadata.yaml (the run's policy, scenario, seed; may be empty)."""
    meta = path / "metadata.yaml"
    if not meta.is_file():
        return {}
    info = yaml.safe_load(meta.read_text()).get("rosbag2_bagfile_information", {})
    return {str(k): str(v) for k, v in (info.get("custom_data") or {}).items()}
