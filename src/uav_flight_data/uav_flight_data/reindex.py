"""Recover a bag whose recorder was killed (no rclpy): rebuild its MCAP summary and metadata.yaml.

A SIGKILLed (or crashed) recorder leaves ``<bag>/<bag>.mcap`` without its summary, footer and
without ``metadata.yaml``: rosbags and ros2 bag refuse it. Everything up to its last complete
record is intact (the recorder flushes whole chunks), so this keeps that prefix, closes it with a
footer so rosbags' MCAP reader can scan it, and writes the messages again through the rosbags
writer, which produces a complete bag (version 9, summary, metadata.yaml) in place.
"""

from __future__ import annotations

import shutil
import struct
import tempfile
from dataclasses import dataclass
from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.storage_mcap import McapReader

from uav_flight_data.recorder import BAG_VERSION
from uav_flight_data.typestore import STORE

MAGIC = b"\x89MCAP0\r\n"
DATA_END, FOOTER = 0x0F, 0x02


class RecoveryError(Exception):
    """A directory that is not a recoverable bag."""


@dataclass(frozen=True)
class Recovered:
    messages: int
    topics: int
    dropped_bytes: int          # the incomplete tail that was cut off
    skipped_topics: list[str]   # of types the typestore does not define (not rewritten)


def complete_prefix(path: Path) -> int:
    """Byte length of the MCAP file's header and complete top-level records (stops at a footer)."""
    size = path.stat().st_size
    with path.open("rb") as f:
        head = f.read(8)
        if len(head) < 8:
            raise RecoveryError(f"{path}: empty (the recorder died before its first flush)")
        if head != MAGIC:
            raise RecoveryError(f"{path}: not an MCAP file")
        end = 8
        while end + 9 <= size:
            f.seek(end)
            op, length = struct.unpack("<BQ", f.read(9))
            if op in (DATA_END, FOOTER) or end + 9 + length > size:
                break
            end += 9 + length
    return end


def _closed_copy(src: Path, length: int, dst: Path) -> None:
    """``src``'s first ``length`` bytes, then a data-end record and a footer without summary."""
    with src.open("rb") as f, dst.open("wb") as out:
        left = length
        while left > 0:
            block = f.read(min(left, 1 << 20))
            out.write(block)
            left -= len(block)
        out.write(struct.pack("<BQI", DATA_END, 4, 0))
        out.write(struct.pack("<BQQQI", FOOTER, 20, 0, 0, 0) + MAGIC)


def recover(bag: str | Path) -> Recovered:
    """Rebuild ``bag`` (a directory holding one ``.mcap`` and no metadata.yaml) in place."""
    bag = Path(bag)
    if not bag.is_dir():
        raise RecoveryError(f"{bag}: no such bag directory")
    if (bag / "metadata.yaml").exists():
        raise RecoveryError(f"{bag}: has a metadata.yaml already (a closed bag, nothing to recover)")
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise RecoveryError(f"{bag}: expected one .mcap file, found {len(files)}")
    mcap = files[0]
    keep = complete_prefix(mcap)
    with tempfile.TemporaryDirectory(dir=bag.parent, prefix=f".{bag.name}.reindex-") as tmp:
        closed = Path(tmp) / "closed.mcap"
        _closed_copy(mcap, keep, closed)
        reader = McapReader(closed)
        reader.open()
        try:
            messages = sorted(reader.messages_scan(reader.connections), key=lambda m: m[1])
            rebuilt = Path(tmp) / bag.name
            writer = Writer(rebuilt, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
            writer.open()
            out = {conn.id: writer.add_connection(conn.topic, conn.msgtype, typestore=STORE,
                                                  offered_qos_profiles=conn.ext.offered_qos_profiles)
                   for conn in reader.connections if conn.msgtype in STORE.types}
            skipped = sorted(c.topic for c in reader.connections if c.id not in out)
            written = 0
            for conn, t_ns, data in messages:
                if conn.id in out:
                    writer.write(out[conn.id], t_ns, data)
                    written += 1
            writer.close()
        finally:
            reader.close()
        dropped = mcap.stat().st_size - keep
        mcap.unlink()
        for f in rebuilt.iterdir():
            shutil.move(str(f), bag / f.name)
    return Recovered(written, len(out), dropped, skipped)
