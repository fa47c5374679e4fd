"""Recording: the flight_recorder node against a real publisher process over real DDS, real bags.

- the pure parts: offered QoS into rosbag2 metadata and the subscription that matches it, /tf built
  from odometry (map-posed and odom-posed), the recorder core writing a version 9 MCAP bag;
- nothing lost: a publisher process streams thousands of messages (3 odometry topics, 3 SINR
  topics and /clock at a lockstep run's pace, a latched topic published before the recorder
  started) with the stack's QoS, and every one of them is in the bag;
- SIGINT and SIGTERM both close the bag with its metadata; ``--topics`` selects;
- SIGKILL leaves an MCAP without metadata.yaml, which ``flight_recorder --reindex`` recovers.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from ros_support import Domain  # noqa: E402
from rosbags.rosbag2 import Reader  # noqa: E402
from uav_flight_data.typestore import STORE  # noqa: E402

from uav_flight_data.qos_map import RECORD_DEPTH, bag_qos, subscription_qos  # noqa: E402
from uav_flight_data.recorder import Recorder, RecorderError  # noqa: E402
from uav_flight_data.transforms import TF, TF_STATIC, TF_TYPE, TfBuilder  # noqa: E402
from uav_msgs_py import frames, outgoing, qos  # noqa: E402

UAVS = 3

PUBLISHER = r'''
"""Test publisher: a latched topic first, then STEPS steps of /clock, odometry and SINR per UAV."""
import json, sys, time
import rclpy
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from uav_interfaces.msg import FleetOutcomes, SinrMeasurement
from uav_msgs_py import outgoing, qos
from uav_msgs_py.outcomes import Outcome, OutcomeRow

steps, uavs, rate_hz = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
rclpy.init()
node = rclpy.create_node("test_publisher")
latched = node.create_publisher(FleetOutcomes, "/world/outcomes", qos.LATCHED)
rows = [OutcomeRow(j, Outcome.FLYING, float("nan"), 10.0 + j) for j in range(uavs)]
latched.publish(outgoing.outcomes_msg(0.0, rows))
clock = node.create_publisher(Clock, "/clock", qos.CLOCK_PUB)
odom = [node.create_publisher(Odometry, f"/uav{j}/odom", qos.SENSOR_PUB) for j in range(uavs)]
sinr = [node.create_publisher(SinrMeasurement, f"/uav{j}/sinr", qos.SENSOR_PUB) for j in range(uavs)]
stream = [clock, *odom, *sinr]
deadline = time.monotonic() + 40
while any(p.get_subscription_count() < 1 for p in stream + [latched]) and time.monotonic() < deadline:
    time.sleep(0.05)
time.sleep(0.3)
start = time.monotonic()
for k in range(steps):
    t = 0.5 * k
    clock.publish(outgoing.clock_msg(t))
    for j in range(uavs):
        odom[j].publish(outgoing.to_msg(outgoing.odometry(f"uav{j}", t, (float(k), 10.0 * j), 50.0, 0.0, (2.0, 0.0))))
    for j in range(uavs):
        sinr[j].publish(outgoing.to_msg(outgoing.sinr(f"uav{j}", t, 0.1 * k, 0, (0.0, 0.0), -3.0, -2.0, 5, k)))
    time.sleep(max(0.0, start + (k + 1) / rate_hz - time.monotonic()))
acked = all(p.wait_for_all_acked(rclpy.duration.Duration(seconds=20)) for p in stream)
print(json.dumps({"acked": acked, "steps": steps, "seconds": time.monotonic() - start}), flush=True)
node.destroy_node()
rclpy.shutdown()
'''


# --- pure parts --------------------------------------------------------------------------------

def test_offered_qos_goes_into_the_metadata_and_the_subscription_matches_it():
    latched, sensor = bag_qos(qos.LATCHED), bag_qos(qos.SENSOR_PUB)
    assert (latched.reliability.name, latched.durability.name, latched.depth) == \
        ("RELIABLE", "TRANSIENT_LOCAL", 1)
    assert (sensor.history.name, sensor.depth, sensor.durability.name) == ("KEEP_LAST", 10, "VOLATILE")
    # every publisher reliable and latched: so is the request (latched history delivered)
    assert subscription_qos([latched, latched]) == subscription_qos([latched])
    want = subscription_qos([latched])
    assert want.reliable and want.transient_local and want.depth >= RECORD_DEPTH
    # one best-effort or volatile publisher: a request it can match
    mixed = subscription_qos([latched, bag_qos(qos.SENSOR_SUB)])
    assert not mixed.reliable and not mixed.transient_local


def _cdr(msg) -> bytes:
    from rclpy.serialization import serialize_message

    return serialize_message(msg)


def _odom(ns: str, t: float, x: float, y: float = 0.0, yaw: float = 0.0) -> bytes:
    """CDR of the odometry the simulator publishes (pose in map, 2 m/s forward)."""
    return _cdr(outgoing.to_msg(outgoing.odometry(ns, t, (x, y), 50.0, yaw, (2.0, 0.0))))


def _transforms(raw: bytes) -> list:
    return STORE.deserialize_cdr(raw, TF_TYPE).transforms


def test_tf_from_map_posed_odometry_is_the_pose_below_an_identity_static():
    tf = TfBuilder()
    out = tf.on_odometry("/uav2/odom", _odom("uav2", 1.5, 12.0, -4.0, 0.7))
    assert [topic for topic, _ in out] == [TF_STATIC, TF]
    (static,) = _transforms(out[0][1])
    assert (static.header.frame_id, static.child_frame_id) == ("map", "uav2/odom")
    t = static.transform.translation
    assert (t.x, t.y, t.z) == (0.0, 0.0, 0.0)
    (dynamic,) = _transforms(out[1][1])
    assert (dynamic.header.frame_id, dynamic.child_frame_id) == ("uav2/odom", "uav2/base_link")
    assert (dynamic.header.stamp.sec, dynamic.header.stamp.nanosec) == (1, 500_000_000)
    p = dynamic.transform.translation
    assert (p.x, p.y, p.z) == (12.0, -4.0, 50.0)
    q = dynamic.transform.rotation
    assert (q.x, q.y, q.z, q.w) == pytest.approx(frames.yaw_to_quaternion(0.7))
    # the static transform goes out once per UAV, the dynamic one with every message
    again = tf.on_odometry("/uav2/odom", _odom("uav2", 2.0, 13.0, -4.0, 0.7))
    assert [topic for topic, _ in again] == [TF]


def test_tf_from_odom_posed_odometry_uses_the_announced_origin():
    tf = TfBuilder()
    origin = (30.0, 40.0, 0.0)
    msg = outgoing.to_msg(outgoing.odometry("uav1", 0.5, (35.0, 41.0), 50.0, 0.0, (1, 0), origin=origin))
    assert tf.on_odometry("/uav1/odom", _cdr(msg)) == [] and tf.skipped == 1   # no origin heard yet
    (topic, raw), = tf.on_origin("/uav1/odom_origin", _cdr(outgoing.odom_origin_msg("uav1", 0.0, origin)))
    assert topic == TF_STATIC
    (static,) = _transforms(raw)
    t = static.transform.translation
    assert (static.child_frame_id, (t.x, t.y, t.z)) == ("uav1/odom", origin)
    out = dict(tf.on_odometry("/uav1/odom", _cdr(msg)))
    (dynamic,) = _transforms(out[TF])
    p = dynamic.transform.translation
    assert (p.x + origin[0], p.y + origin[1], p.z + origin[2]) == (35.0, 41.0, 50.0)
    # a second UAV's static transform joins the first on the latched topic
    out = dict(tf.on_odometry("/uav0/odom", _odom("uav0", 0.5, 1.0, 2.0)))
    assert [s.child_frame_id for s in _transforms(out[TF_STATIC])] == ["uav0/odom", "uav1/odom"]


def test_recorder_core_writes_a_version_9_mcap_bag(tmp_path):
    bag = tmp_path / "bag"
    rec = Recorder(bag, custom_data={"policy": "orca"})
    rec.add_topic("/uav0/odom", "nav_msgs/msg/Odometry", [bag_qos(qos.SENSOR_PUB)])
    rec.add_topic("/world/outcomes", "uav_interfaces/msg/FleetOutcomes", [bag_qos(qos.LATCHED)])
    sent = 25
    for k in range(sent):
        rec.write("/uav0/odom", _odom("uav0", 0.5 * k, k), 1000 + k)
        if k == 10:
            rec.flush()
    rec.write("/world/outcomes", _cdr(outgoing.outcomes_msg(0.0, [])), 2000)
    rec.close()
    rec.close()  # idempotent
    meta = (bag / "metadata.yaml").read_text()
    assert "version: 9" in meta and "storage_identifier: mcap" in meta and "policy: orca" in meta
    assert (bag / "bag.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        offered = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    assert counts == {"/uav0/odom": sent, "/world/outcomes": 1, TF: sent, TF_STATIC: 1}
    assert offered["/world/outcomes"] == [bag_qos(qos.LATCHED)]
    assert offered["/uav0/odom"] == [bag_qos(qos.SENSOR_PUB)]
    with pytest.raises(RecorderError, match="exists already"):
        Recorder(bag)
    with pytest.raises(RecorderError, match="bad topic regex"):
        Recorder(tmp_path / "other", "([")


def test_reindex_keeps_every_flushed_chunk_and_drops_a_partial_tail(tmp_path):
    from uav_flight_data.reindex import RecoveryError, recover

    rec = Recorder(tmp_path / "live")
    rec.add_topic("/uav0/odom", "nav_msgs/msg/Odometry", [bag_qos(qos.SENSOR_PUB)])
    flushed, pending = (12, 9), 5
    k = 0
    for n in (*flushed, pending):
        for _ in range(n):
            rec.write("/uav0/odom", _odom("uav0", 0.5 * k, k), k)
            k += 1
        if n != pending:
            rec.flush()
    crashed = tmp_path / "crashed"
    crashed.mkdir()
    on_disk = (tmp_path / "live" / "live.mcap").read_bytes()   # what a SIGKILL would leave
    tail = b"\x06" + (10_000).to_bytes(8, "little") + b"half a chunk"
    (crashed / "crashed.mcap").write_bytes(on_disk + tail)
    rec.close()
    done = recover(crashed)
    assert done.dropped_bytes == len(tail) and done.skipped_topics == []
    with Reader(crashed) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        offered = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    assert counts == {"/uav0/odom": sum(flushed), TF: sum(flushed), TF_STATIC: 1}
    assert offered["/uav0/odom"] == [bag_qos(qos.SENSOR_PUB)]
    assert done.messages == sum(counts.values())
    with pytest.raises(RecoveryError, match="metadata.yaml"):
        recover(crashed)
    with pytest.raises(RecoveryError, match="no such bag"):
        recover(tmp_path / "nothing")


# --- the node, over DDS ------------------------------------------------------------------------

def _recorder(domain: Domain, log: Path, *args: str) -> subprocess.Popen:
    exe = Path(sys.executable).parent / "flight_recorder"
    out = open(log, "w")
    proc = subprocess.Popen([str(exe), *args], stdout=out, stderr=subprocess.STDOUT, env=domain.env,
                            start_new_session=True)
    out.close()
    return proc


def _publish(domain: Domain, tmp_path: Path, steps: int, rate_hz: float) -> dict:
    script = tmp_path / "publisher.py"
    script.write_text(PUBLISHER)
    proc = subprocess.run([sys.executable, str(script), str(steps), str(UAVS), str(rate_hz)], env=domain.env,
                          capture_output=True, text=True, timeout=90)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _stop(proc: subprocess.Popen, sig: int, log: Path) -> int:
    os.killpg(proc.pid, sig)
    try:
        return proc.wait(20)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail(f"the recorder ignored {signal.Signals(sig).name}:\n{log.read_text()[-3000:]}")


def _stamps(bag: Path) -> dict[str, list[float]]:
    """Per topic, the stamp (s) of every message in the bag (the clock's time for /clock)."""
    out: dict[str, list[float]] = {}
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            msg = STORE.deserialize_cdr(raw, conn.msgtype)
            stamp = msg.clock if conn.topic == "/clock" else getattr(msg, "header", None)
            stamp = getattr(stamp, "stamp", stamp)
            out.setdefault(conn.topic, []).append(None if stamp is None else stamp.sec + stamp.nanosec * 1e-9)
    return out


@pytest.mark.parametrize("sig,steps", [(signal.SIGINT, 500), (signal.SIGTERM, 120)],
                         ids=["SIGINT", "SIGTERM"])
def test_every_message_is_recorded_and_the_signal_closes_the_bag(tmp_path, sig, steps):
    domain = Domain()
    bag, log = tmp_path / "bag", tmp_path / "recorder.log"
    try:
        recorder = _recorder(domain, log, "--output", str(bag), "--topics", "^/(clock|world|uav)")
        sent = _publish(domain, tmp_path, steps, rate_hz=50.0)
        assert sent["acked"], "the publisher's messages were not all acknowledged"
        time.sleep(0.5)
        code = _stop(recorder, sig, log)
    finally:
        domain.close()
    assert code == 0, log.read_text()[-3000:]
    assert (bag / "metadata.yaml").is_file(), log.read_text()[-3000:]
    stamps = _stamps(bag)
    expected = [0.5 * k for k in range(steps)]
    topics = ["/clock"] + [f"/uav{j}/{name}" for name in ("odom", "sinr") for j in range(UAVS)]
    for topic in topics:
        assert sorted(stamps.get(topic, [])) == pytest.approx(expected), \
            f"{topic}: {len(stamps.get(topic, []))} of {steps} recorded"
    assert len(stamps["/world/outcomes"]) == 1          # latched before the recorder subscribed
    assert len(stamps[TF]) == UAVS * steps              # one transform per odometry message
    assert len(stamps[TF_STATIC]) == UAVS               # one more static transform per UAV
    assert "/rosout" not in stamps and "/parameter_events" not in stamps   # --topics selected
    with Reader(bag) as reader:
        assert reader.message_count == sum(map(len, stamps.values()))
    total = sum(len(stamps[t]) for t in topics) + 1
    print(f"\n{signal.Signals(sig).name}: {total} messages published and recorded, 0 lost, "
          f"bag {sum(f.stat().st_size for f in bag.iterdir())} bytes, {sent['seconds']:.1f} s")


def test_a_killed_recorder_leaves_an_mcap_that_reindex_recovers(tmp_path):
    domain = Domain()
    bag, log = tmp_path / "bag", tmp_path / "recorder.log"
    steps = 60
    try:
        recorder = _recorder(domain, log, "--output", str(bag), "--topics", "^/(clock|world|uav)",
                             "--ros-args", "-p", "flush_period:=0.3")
        assert _publish(domain, tmp_path, steps, rate_hz=50.0)["acked"]
        time.sleep(1.5)   # several flush periods: every message is in a flushed chunk
        os.killpg(recorder.pid, signal.SIGKILL)
        recorder.wait(10)
    finally:
        domain.close()
    assert not (bag / "metadata.yaml").exists()
    assert [p.suffix for p in bag.iterdir()] == [".mcap"]
    analyze = subprocess.run([str(Path(sys.executable).parent / "uav-analyze"), str(bag)],
                             capture_output=True, text=True, timeout=60)
    assert analyze.returncode == 2 and "--reindex" in analyze.stderr and "Traceback" not in analyze.stderr
    exe = str(Path(sys.executable).parent / "flight_recorder")
    fixed = subprocess.run([exe, "--reindex", str(bag)], capture_output=True, text=True, timeout=60)
    assert fixed.returncode == 0, fixed.stdout + fixed.stderr
    stamps = _stamps(bag)
    for topic in ["/clock"] + [f"/uav{j}/odom" for j in range(UAVS)]:
        assert len(stamps[topic]) == steps, topic
    assert len(stamps[TF]) == UAVS * steps
    again = subprocess.run([exe, "--reindex", str(bag)], capture_output=True, text=True, timeout=60)
    assert again.returncode == 2 and len(again.stderr.strip().splitlines()) == 1


def test_the_recorder_refuses_an_existing_output_in_one_line(tmp_path):
    domain = Domain()
    log = tmp_path / "recorder.log"
    try:
        proc = _recorder(domain, log, "--output", str(tmp_path))
        code = proc.wait(60)
    finally:
        domain.close()
    text = log.read_text()
    assert code == 2 and "exists already" in text and "Traceback" not in text, text
