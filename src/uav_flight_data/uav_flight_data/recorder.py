"""The recorder's core (no rclpy): which topics go into the bag, and the rosbag2 writer behind it.

Writes a rosbag2 bag, metadata version 9, MCAP storage, through ``rosbags``: message types from
the typestore (Jazzy's and uav_interfaces'), each topic's offered QoS in its metadata, the serialized (CDR) messages as
received, and ``/tf`` + ``/tf_static`` built from the odometry (``transforms.TfBuilder``).
``flush`` closes the pending MCAP chunk and hands it to the OS, so a crash loses at most what
arrived since the last flush (docs/recording.md: recovering such a bag).
"""

from __future__ import annotations

import re
from pathlib import Path

from rosbags.interfaces import (Connection, Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer

from uav_flight_data.transforms import ODOMETRY_TYPE, ORIGIN_TYPE, TF, TF_STATIC, TF_TYPE, TfBuilder
from uav_flight_data.typestore import STORE
from uav_msgs_py import topics

BAG_VERSION = 9
_INFINITE = QosTime(9223372036, 854775807)
TF_QOS = {  # what tf2's broadcasters offer
    TF: Qos(QosHistory.KEEP_LAST, 100, QosReliability.RELIABLE, QosDurability.VOLATILE, _INFINITE,
            _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, False),
    TF_STATIC: Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
                   _INFINITE, _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, False),
}


class RecorderError(Exception):
    """A recorder that cannot start (bad regex, existing output)."""


def known_type(types: list[str]) -> str | None:
    """The first of a topic's types that the typestore defines (None: none can be recorded)."""
    return next((t for t in types if t in STORE.types), None)


class Recorder:
    """One bag being written: selection, connections, messages, derived transforms."""

    def __init__(self, path: str | Path, pattern: str = "", custom_data: dict[str, str] | None = None):
        try:
            self.pattern = re.compile(pattern)
        except re.error as exc:
            raise RecorderError(f"bad topic regex {pattern!r}: {exc}") from None
        self.path = Path(path)
        if self.path.exists():
            raise RecorderError(f"{self.path} exists already; give a new bag directory")
        self.writer = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        for key, value in (custom_data or {}).items():
            self.writer.set_custom_data(key, value)
        self.writer.open()
        self.tf = TfBuilder()
        self.connections: dict[str, Connection] = {}
        self.types: dict[str, str] = {}
        self.closed = False

    def selected(self, topic: str) -> bool:
        """Whether a topic of the graph is to be recorded (``re.search``; /tf and /tf_static are
        built here instead, so another publisher's are not recorded)."""
        return topic not in (TF, TF_STATIC) and self.pattern.search(topic) is not None

    def add_topic(self, topic: str, msgtype: str, offered: list[Qos]) -> None:
        """Open the bag's connection for ``topic`` with the publishers' offered QoS."""
        self.connections[topic] = self.writer.add_connection(topic, msgtype, typestore=STORE,
                                                             offered_qos_profiles=offered)
        self.types[topic] = msgtype

    def write(self, topic: str, data: bytes, t_ns: int) -> list[tuple[str, bytes]]:
        """Write one received message; returns the transforms derived from it (topic, CDR)."""
        self.writer.write(self.connections[topic], t_ns, data)
        kind = self.types[topic]
        if kind == ODOMETRY_TYPE and topics.parse_uav_topic(topic, topics.ODOM) is not None:
            derived = self.tf.on_odometry(topic, data)
        elif kind == ORIGIN_TYPE and topics.parse_uav_topic(topic, topics.ODOM_ORIGIN) is not None:
            derived = self.tf.on_origin(topic, data)
        else:
            return []
        for tf_topic, raw in derived:
            if tf_topic not in self.connections:
                self.connections[tf_topic] = self.writer.add_connection(
                    tf_topic, TF_TYPE, typestore=STORE, offered_qos_profiles=[TF_QOS[tf_topic]])
            self.writer.write(self.connections[tf_topic], t_ns, raw)
        return derived

    def counts(self) -> dict[str, int]:
        """Messages written so far, per topic."""
        return {topic: self.writer.counts[c.id] for topic, c in self.connections.items()}

    def flush(self) -> None:
        """Close the pending MCAP chunk and write it through to the OS."""
        storage = self.writer.storage
        if not self.closed and storage is not None and storage.chunk.msgs:
            storage.close_chunk()
            storage.bio.flush()

    def close(self) -> None:
        """Write the MCAP summary and metadata.yaml (idempotent)."""
        if not self.closed:
            self.closed = True
            self.writer.close()
