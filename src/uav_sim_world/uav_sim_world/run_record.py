"""The record a ROS run leaves in its run directory, and the reports made from it (no rclpy).

``sim_world_node`` writes the record (``SimSession.record()`` plus node statistics) as JSON when
the flight ends; ``uav-launch`` prints ``outcome_table`` from it and ``scripts/demo.sh`` draws
``save_record_png``. Floats are written with Python's ``repr`` (JSON), so positions read back
exactly; compactly (no indent), which lets json use its C encoder: a third of the time, and
the simulator writes it during the flight.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from uav_msgs_py.scenario import load_scenario
from uav_msgs_py.topics import uav_ns
from uav_sim_world.cases import Case
from uav_sim_world.metrics import Metrics, summarise
from uav_msgs_py.outcomes import Outcome

def write_record(path: str | Path, record: dict) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(record, separators=(",", ":")) + "\n")
    tmp.replace(path)
    return path


def read_record(path: str | Path) -> dict:
    return json.loads(Path(path).read_text())


def _codes(record: dict) -> np.ndarray:
    return np.array([Outcome.from_label(name) for name in record["outcomes"]], dtype=np.int8)


def record_metrics(record: dict) -> Metrics:
    """Section VI metrics (SR, CR, DR, stuck, AMT, ...) over the run's UAVs."""
    return summarise(_codes(record), np.array(record["end_time_s"], dtype=float),
                     np.array(record["straight_time_s"], dtype=float),
                     np.array(record["min_separation_m"], dtype=float))


def _fmt(value: float, spec: str) -> str:
    return "-" if value is None or not math.isfinite(value) else format(value, spec)


def outcome_table(record: dict) -> str:
    """Per-UAV outcomes, then SR / CR / DR / stuck / AMT over the run, then any node restarts."""
    lines = [f"{'uav':<6} {'outcome':<14} {'time s':>7} {'straight s':>10} {'extra s':>8} {'held':>5}"]
    held = record.get("held_steps", [0] * record["uavs"])
    codes = _codes(record)
    for j in range(record["uavs"]):
        end, straight = record["end_time_s"][j], record["straight_time_s"][j]
        extra = end - straight if codes[j] == Outcome.SUCCESS else float("nan")
        lines.append(f"{uav_ns(j):<6} {record['outcomes'][j]:<14} {_fmt(end, '7.2f'):>7} "
                     f"{_fmt(straight, '10.2f'):>10} {_fmt(extra, '8.2f'):>8} {held[j]:>5}")
    m = record_metrics(record)
    lines.append(f"SR {m.success_rate:.3f}  CR {m.collision_rate:.3f}  DR {m.disconnection_rate:.3f}  "
                 f"stuck {m.stuck_rate:.3f}  AMT {_fmt(m.amt_s, '.2f')} s  "
                 f"min separation {_fmt(m.min_separation_m, '.2f')} m  "
                 f"({record['uavs']} UAVs, {record['steps']} steps, scenario {record['scenario']}, "
                 f"case {record['case']} seed {record['seed']})")
    if record.get("episodes"):
        lines.append(loop_summary(record["episodes"]))
    for r in record.get("restarts", []):
        lines.append(f"restarted {r['node']} at {r['at_s']:.1f} s wall (it exited with {r['exit']})")
    return "\n".join(lines)


def loop_summary(episodes: list[dict]) -> str:
    """One line over every case a loop run finished: SR / CR / DR / stuck / AMT of all flights."""
    codes = np.concatenate([_codes(e) for e in episodes])
    end = np.concatenate([np.array(e["end_time_s"], dtype=float) for e in episodes])
    straight = np.concatenate([np.array(e["straight_time_s"], dtype=float) for e in episodes])
    separation = np.concatenate([np.array(e["min_separation_m"], dtype=float) for e in episodes])
    m = summarise(codes, end, straight, separation)
    return (f"loop: {len(episodes)} finished cases, {codes.size} flights: SR {m.success_rate:.3f}  "
            f"CR {m.collision_rate:.3f}  DR {m.disconnection_rate:.3f}  stuck {m.stuck_rate:.3f}  "
            f"AMT {_fmt(m.amt_s, '.2f')} s")


def record_case(record: dict) -> Case:
    return Case(int(record["seed"]), record["case"], np.array(record["starts"], dtype=float),
                np.array(record["goals"], dtype=float))


def save_record_png(record: dict, path: str | Path, title: str | None = None) -> Path:
    """The run's trajectories over the scenario's coverage map, drawn as ``uav-analyze`` draws a
    bag's (``uav_cellular_model.plotting.trajectory_figure``)."""
    from uav_cellular_model.coverage import coverage_map
    from uav_cellular_model.plotting import CoverageGrid, FlownTrack, save_trajectory_figure
    from uav_sim_world.plotting import flown_path

    scenario = load_scenario(record.get("scenario_source") or record["scenario"])
    positions = np.array(record["positions"], dtype=float)
    case, codes = record_case(record), _codes(record)
    tracks = [FlownTrack(j, flown_path(positions[:, j]), case.goals[j], Outcome(int(codes[j])))
              for j in range(case.agents)]
    if title is None:
        m = record_metrics(record)
        policy = record.get("policy") or "policy nodes"
        title = (f"ROS run: {policy} on {record['scenario']}, {record['uavs']} UAVs: SR {m.success_rate:.2f}, "
                 f"CR {m.collision_rate:.2f}, DR {m.disconnection_rate:.2f}, case seed {case.seed}")
    active = scenario.gbs_xy[scenario.gbs_active]
    return save_trajectory_figure(path, tracks, title, coverage=CoverageGrid.of_map(coverage_map(scenario)),
                                  gbs_xy=active)
