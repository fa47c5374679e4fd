"""uav-analyze: a bag read back with rosbags alone.

- a synthetic bag (the contract's messages written with the rosbags writer): trajectories in both
  pose frames, lockstep re-sends, outcomes, SINR spells, closest approach inside a step, coverage,
  GBSs; the JSON (uav-eval's keys), the figures and the CSVs;
- bad paths: one line naming the path, exit status 2, no traceback;
- a 3-UAV lockstep run of ``launch_sim.sh --record``: an MCAP, version 9 bag that rosbags reads,
  and uav-analyze gives the outcomes and rates of the run record and of the launcher's table.
"""

from __future__ import annotations

import csv
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader, StoragePlugin, Writer

from uav_flight_data.typestore import STORE
from uav_msgs_py import outgoing, qos
from uav_msgs_py.outcomes import Outcome, OutcomeRow
from uav_msgs_py.scenario import load_scenario
from uav_sim_world.run_record import read_record, record_metrics

BIN = Path(sys.executable).parent
DT = 0.5
STEPS = 30
THRESHOLD_DB = -3.0
ORIGIN1 = (100.0, 50.0, 0.0)     # uav1 flies in its own odom frame, origin here in map
END = {0: ("success", 12.0, 9.5), 1: ("collision", 10.5, 8.0)}
SPELLS0 = [(4, 7), (10, STEPS)]  # uav0's SINR below the threshold on steps [a, b)


def uav_xy(uav: int, t: float) -> np.ndarray:
    """Straight flights that cross: the closest approach falls between two samples."""
    k = t / DT
    return np.array([k, 0.0]) if uav == 0 else np.array([20.5, 20.0 - k])


def _cdr(msg) -> bytes:
    from rclpy.serialization import serialize_message

    return serialize_message(msg)


def write_synthetic_bag(path: Path) -> None:
    """Two UAVs as the stack publishes them, written through the rosbags writer."""
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_custom_data("policy", "orca")
    writer.set_custom_data("seed", "2000007")
    writer.open()
    conns = {}

    def put(topic: str, msgtype: str, msg, t_s: float, profile=qos.SENSOR_PUB):
        if topic not in conns:
            from uav_flight_data.qos_map import bag_qos
            conns[topic] = writer.add_connection(topic, msgtype, typestore=STORE,
                                                 offered_qos_profiles=[bag_qos(profile)])
        writer.write(conns[topic], int(t_s * 1e9) + 1, _cdr(msg))

    covered = np.zeros((8, 10), dtype=bool)
    covered[:, :6] = True
    grid = outgoing.occupancy_grid(0.0, -10.0, -10.0, 5.0, covered)
    put("/coverage", "nav_msgs/msg/OccupancyGrid", grid, 0, qos.LATCHED)
    gbs = outgoing.gbs_msg(0.0, np.array([[0.0, 30.0], [25.0, -5.0]]), 25.0)
    put("/gbs", "geometry_msgs/msg/PoseArray", gbs, 0, qos.LATCHED)
    origin = outgoing.odom_origin_msg("uav1", 0.0, ORIGIN1)
    put("/uav1/odom_origin", "geometry_msgs/msg/TransformStamped", origin, 0, qos.LATCHED)
    for j in END:
        goal = outgoing.goal_msg(0.0, uav_xy(j, STEPS * DT), 50.0)
        put(f"/uav{j}/goal", "geometry_msgs/msg/PoseStamped", goal, 0, qos.LATCHED)
    flying = [OutcomeRow(j, Outcome.FLYING, math.nan, END[j][2]) for j in END]
    put("/world/outcomes", "uav_interfaces/msg/FleetOutcomes", outgoing.outcomes_msg(0.0, flying), 0,
        qos.LATCHED)
    last1 = int(END[1][1] / DT)
    for k in range(STEPS):
        t = k * DT
        for j in END:
            if j == 1 and k > last1:
                continue
            origin = ORIGIN1 if j == 1 else None
            msg = outgoing.to_msg(outgoing.odometry(f"uav{j}", t, uav_xy(j, t), 50.0, 0.0, (2.0, 0.0), origin=origin))
            for _ in range(2 if (j, k) == (0, 5) else 1):   # a lockstep re-send
                put(f"/uav{j}/odom", "nav_msgs/msg/Odometry", msg, t)
            below = j == 0 and any(a <= k < b for a, b in SPELLS0)
            sinr = THRESHOLD_DB - 1.0 - 0.1 * k if below else 4.0 + 0.1 * k
            put(f"/uav{j}/sinr", "uav_interfaces/msg/SinrMeasurement",
                outgoing.to_msg(outgoing.sinr(f"uav{j}", t, sinr, k % 2, (0.0, 30.0), THRESHOLD_DB, -2.0, 5, k)), t)
    final = [OutcomeRow(j, Outcome.from_label(END[j][0]), *END[j][1:]) for j in END]
    put("/world/outcomes", "uav_interfaces/msg/FleetOutcomes", outgoing.outcomes_msg(STEPS * DT, final),
        STEPS * DT, qos.LATCHED)
    writer.close()


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    out = tmp_path_factory.mktemp("analyze")
    bag = out / "bag"
    write_synthetic_bag(bag)
    proc = subprocess.run([str(BIN / "uav-analyze"), str(bag), "--json", str(out / "report.json"),
                           "--png", str(out / "png"), "--csv", str(out / "csv")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return out, proc, json.loads((out / "report.json").read_text())


def test_outcomes_and_rates_from_the_last_outcomes_message(synthetic):
    _, proc, report = synthetic
    from uav_harness.eval_cli import JSON_KEYS

    assert set(JSON_KEYS) <= set(report)
    assert [u["outcome"] for u in report["uavs"]] == [END[j][0] for j in END]
    outcomes = [END[j][0] for j in END]
    assert report["success_rate"] == outcomes.count("success") / len(END)
    assert report["collision_rate"] == outcomes.count("collision") / len(END)
    assert report["disconnection_rate"] == report["stuck_rate"] == 0.0
    extra = [END[j][1] - END[j][2] for j in END if END[j][0] == "success"]
    assert report["amt_s"] == pytest.approx(sum(extra) / len(extra))
    assert (report["agents"], report["episodes"], report["policy"], report["seed"]) == (2, 1, "orca", 2000007)
    assert report["uavs"][0]["extra_time_s"] == pytest.approx(extra[0])
    assert report["uavs"][1]["extra_time_s"] is None
    line = proc.stdout.strip().splitlines()[-1]
    assert line.startswith(f"SR {report['success_rate']:.3f}  CR {report['collision_rate']:.3f}"), line


def test_tracks_are_in_map_with_one_sample_per_stamp(synthetic):
    out, _, report = synthetic
    last1 = int(END[1][1] / DT)
    assert [u["odometry_samples"] for u in report["uavs"]] == [STEPS, last1 + 1]
    rows = {j: list(csv.DictReader((out / "csv" / f"uav{j}.csv").open())) for j in END}
    for j, table in rows.items():
        for row in table:
            if row["x_m"]:
                xy = [float(row["x_m"]), float(row["y_m"])]
                np.testing.assert_allclose(xy, uav_xy(j, float(row["t_s"])), atol=1e-9)
    assert [float(r["t_s"]) for r in rows[0]] == [k * DT for k in range(STEPS)]
    flown = np.linalg.norm(uav_xy(0, (STEPS - 1) * DT) - uav_xy(0, 0))   # a straight line
    assert report["uavs"][0]["path_length_m"] == pytest.approx(flown)


def test_min_separation_is_the_closest_approach_between_samples(synthetic):
    _, _, report = synthetic
    last1 = int(END[1][1] / DT)
    tau = np.linspace(0.0, last1 * DT, 200_001)   # both flying: dense check of the straight flights
    gap = np.linalg.norm(np.stack([uav_xy(0, t) - uav_xy(1, t) for t in tau]), axis=1).min()
    sampled = min(np.linalg.norm(uav_xy(0, k * DT) - uav_xy(1, k * DT)) for k in range(last1 + 1))
    assert gap < sampled - 0.1          # the closest approach is inside a step
    for row in report["uavs"]:
        assert row["min_separation_m"] == pytest.approx(gap, abs=1e-6)
    assert report["min_separation_m"] == pytest.approx(gap, abs=1e-6)


def test_disconnection_spells_and_sinr(synthetic):
    _, _, report = synthetic
    spells = report["uavs"][0]["disconnection_spells"]
    assert [(s["start_s"], s["samples"]) for s in spells] == [(a * DT, b - a) for a, b in SPELLS0]
    ends = [b * DT if b < STEPS else (STEPS - 1) * DT for _, b in SPELLS0]   # back above, or the last sample
    assert [s["end_s"] for s in spells] == ends
    assert all(s["min_sinr_db"] < THRESHOLD_DB for s in spells)
    assert report["uavs"][1]["disconnection_spells"] == []
    assert report["uavs"][0]["sinr_threshold_db"] == THRESHOLD_DB
    assert report["uavs"][0]["sinr_samples"] == STEPS


def test_sinr_reads_from_the_typed_message_and_from_bags_recorded_before_it():
    """Bags recorded before uav_interfaces carried /<ns>/sinr as a DiagnosticArray of strings."""
    from uav_flight_data.flight import sinr_reading
    from uav_msgs_py import cdr

    typed = outgoing.to_msg(outgoing.sinr("uav1", 2.5, -1.75, 4, (10.0, 20.0), THRESHOLD_DB, -2.0, 5, 5))
    legacy = outgoing.to_msg(cdr.DiagnosticArrayFields(2, 500_000_000, "uav1/base_link", (
        cdr.StatusFields(1, "uav1/sinr", "", "uav1", (("sinr_db", "-1.75"), ("serving_gbs", "4"),
                                                      ("threshold_db", repr(THRESHOLD_DB)))),)))
    for msg in (typed, legacy):
        reading, threshold = sinr_reading(msg)
        assert (reading.stamp_s, reading.sinr_db, reading.serving, threshold) == (2.5, -1.75, 4, THRESHOLD_DB)


def test_outcomes_read_from_the_typed_table_and_from_bags_recorded_before_it():
    """Bags recorded before uav_interfaces carried /world/outcomes as a DiagnosticArray of strings."""
    from uav_flight_data.flight import outcome_table
    from uav_msgs_py import cdr

    rows = [OutcomeRow(0, Outcome.SUCCESS, 12.5, 10.0), OutcomeRow(1, Outcome.FLYING, math.nan, 9.0)]
    typed = outgoing.outcomes_msg(13.0, rows)
    legacy = outgoing.to_msg(cdr.DiagnosticArrayFields(13, 0, "map", tuple(
        cdr.StatusFields(0, f"uav{r.uav}", r.outcome.label, f"uav{r.uav}",
                         (("outcome", r.outcome.label), ("end_time_s", repr(r.end_time_s)),
                          ("straight_time_s", repr(r.straight_time_s)))) for r in rows)))
    for msg in (typed, legacy):
        table = outcome_table(msg)
        assert [table[0].outcome, table[1].outcome] == [Outcome.SUCCESS, Outcome.FLYING]
        assert table[0].end_time_s == 12.5 and math.isnan(table[1].end_time_s) and table[1].straight_time_s == 9.0


def test_figures_and_csv_are_written(synthetic):
    import matplotlib.image

    out, _, _ = synthetic
    for name in ("trajectories.png", "sinr.png"):
        image = matplotlib.image.imread(out / "png" / name)
        assert image.shape[0] > 200 and image.shape[1] > 300 and image.std() > 0.01, name
    header = (out / "csv" / "uav1.csv").read_text().splitlines()[0]
    assert header.split(",")[:3] == ["t_s", "x_m", "y_m"] and "sinr_db" in header


@pytest.mark.parametrize("kind", ["missing", "file", "empty-dir"])
def test_a_path_that_is_not_a_bag_gives_one_line(tmp_path, kind):
    path = tmp_path / "nothing"
    if kind == "file":
        path.write_text("not a bag\n")
    elif kind == "empty-dir":
        path.mkdir()
    proc = subprocess.run([str(BIN / "uav-analyze"), str(path)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "Traceback" not in proc.stderr, proc.stderr


# --- a recorded run of the stack ---------------------------------------------------------------

def _header_stamps(bag: Path) -> dict[str, set[int]]:
    """Per topic with a header, the set of header stamps (ns) in the bag."""
    out: dict[str, set[int]] = {}
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            header = getattr(STORE.deserialize_cdr(raw, conn.msgtype), "header", None)
            if header is not None:
                out.setdefault(conn.topic, set()).add(header.stamp.sec * 10**9 + header.stamp.nanosec)
    return out


def test_a_recorded_lockstep_run_gives_the_launchers_outcomes_and_rates(tmp_path):
    pytest.importorskip("rclpy")
    from ros_support import launch, learned_variant

    policy = learned_variant(3) or "orca"
    bag = tmp_path / "bag"
    proc = launch(tmp_path / "run", "--uavs", "3", "--lockstep", "--policy", policy, "--record", str(bag))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    (mcap,) = bag.glob("*.mcap")
    assert mcap.read_bytes()[:8] == b"\x89MCAP0\r\n"
    with Reader(bag) as reader:
        topics = {c.topic: c.msgcount for c in reader.connections}
    for name in ("/clock", "/world/outcomes", "/gbs", "/coverage", "/tf", "/tf_static",
                 *(f"/uav{j}/{t}" for j in range(3) for t in ("odom", "sinr", "goal", "cmd_vel"))):
        assert topics.get(name, 0) > 0, f"{name} missing from the bag: {topics}"
    # the typed SINR decodes from the bag's own schema: by rosbags given no typestore, and by
    # Foxglove's MCAP reader with its own ROS 2 decoder
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as any_reader:
        conn = next(c for c in any_reader.connections if c.topic == "/uav0/sinr")
        _, _, raw = next(any_reader.messages(connections=[conn]))
        assert conn.msgtype == "uav_interfaces/msg/SinrMeasurement"
        assert isinstance(any_reader.deserialize(raw, conn.msgtype).sinr_db, float)
    with open(mcap, "rb") as f:
        decoded = [(schema.name, m.sinr_db) for schema, _, _, m in
                   make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/uav0/sinr"])]
    assert decoded and all(name == "uav_interfaces/msg/SinrMeasurement" and isinstance(v, float)
                           for name, v in decoded)
    with open(mcap, "rb") as f:
        tables = [(schema.name, m.uavs) for schema, _, _, m in
                  make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/world/outcomes"])]
    assert tables and all(name == "uav_interfaces/msg/FleetOutcomes" for name, _ in tables)
    assert [(u.ns, u.outcome) for u in tables[-1][1]] == [(f"uav{j}", Outcome[record_outcome.upper()])
                                                          for j, record_outcome in
                                                          enumerate(read_record(tmp_path / "run" / "record.json")["outcomes"])]
    # from step 0 on: every odometry stamp has the command answering it in the bag (lockstep: the
    # simulator waited for each one); SINR only where the cellular node measured (under load it
    # drops odometry older than its max_age, and lockstep policies do not wait for SINR)
    stamps = _header_stamps(bag)
    record = read_record(tmp_path / "run" / "record.json")
    for j in range(3):
        odom = stamps[f"/uav{j}/odom"]
        assert min(odom) == 0 and stamps[f"/uav{j}/sinr"] <= odom, j
        if record["held_steps"][j] == 0:
            assert stamps[f"/uav{j}/cmd_vel"] == odom, j
    out = subprocess.run([str(BIN / "uav-analyze"), str(bag), "--json", str(tmp_path / "a.json")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    report = json.loads((tmp_path / "a.json").read_text())
    assert [u["outcome"] for u in report["uavs"]] == record["outcomes"]
    assert [u["end_time_s"] for u in report["uavs"]] == record["end_time_s"]
    assert [u["straight_time_s"] for u in report["uavs"]] == record["straight_time_s"]
    m = record_metrics(record)
    for key in ("success_rate", "collision_rate", "disconnection_rate", "stuck_rate", "amt_s"):
        assert report[key] == pytest.approx(getattr(m, key), nan_ok=True), key
    # each UAV's closest approach: no closer than the simulator's, within a step's flight of it
    # (the odometry of a UAV's last step, after its terminal event, is not published)
    reach = 2 * load_scenario(record["scenario"]).uav.max_speed_mps * record["step_s"]
    for row, sim in zip(report["uavs"], record["min_separation_m"]):
        assert sim - 1e-3 <= row["min_separation_m"] <= sim + reach, (row, sim)
    rates = r"SR \S+  CR \S+  DR \S+  stuck \S+  AMT \S+ s"
    printed = re.search(rates, proc.stdout)
    assert printed and printed.group(0) == re.search(rates, out.stdout).group(0), (proc.stdout, out.stdout)
    for j, outcome in enumerate(record["outcomes"]):
        row = re.compile(rf"^uav{j} +{outcome}", re.M)
        assert row.search(proc.stdout) and row.search(out.stdout), j


def test_a_recorded_loop_run_gives_every_finished_cases_outcomes_and_the_loop_rates(tmp_path):
    pytest.importorskip("rclpy")
    from ros_support import launch

    bag = tmp_path / "bag"
    proc = launch(tmp_path / "run", "--uavs", "2", "--lockstep", "--policy", "orca", "--loop",
                  "--duration", "16", "--record", str(bag))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    finished = read_record(tmp_path / "run" / "record.json")["episodes"]
    assert len(finished) >= 2, "the loop flew fewer than two cases: nothing to tell apart"
    out = subprocess.run([str(BIN / "uav-analyze"), str(bag), "--json", str(tmp_path / "a.json")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    report = json.loads((tmp_path / "a.json").read_text())
    for n, case in enumerate(finished):
        assert [r["outcome"] for r in report["uavs"] if r["episode"] == n] == case["outcomes"], n
        assert [r["end_time_s"] for r in report["uavs"] if r["episode"] == n] == case["end_time_s"], n
    assert report["episodes"] == len(finished)
    rates = r"SR (\S+)  CR (\S+)  DR (\S+)  stuck (\S+)  AMT (\S+) s"
    loop = re.search(r"loop: (\d+) finished cases, \d+ flights: " + rates, proc.stdout)
    mine = re.search(rates, out.stdout.strip().splitlines()[-1])
    assert loop and mine and loop.groups()[1:] == mine.groups(), (proc.stdout, out.stdout)
