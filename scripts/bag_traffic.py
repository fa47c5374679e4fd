#!/usr/bin/env python3
"""Message rate and bandwidth of a recorded run, per topic and per UAV (what crosses hosts).

    .venv/bin/python scripts/bag_traffic.py BAG [--json FILE]

Reads a rosbag2 bag (``launch_sim.sh --record``) with rosbags and prints, for every topic, the
messages, their mean serialised (CDR) size, the rate over the flight and the bandwidth; then
the per-UAV totals (every ``/uav<i>/...`` topic of one UAV, averaged over the UAVs) and the
world-wide ones. The flight is the span between the first and the last ``/uav<i>/odom``
message. Sizes are payloads: DDS adds about 60-100 bytes of RTPS headers per sample.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections import defaultdict
from pathlib import Path

from rosbags.highlevel import AnyReader

UAV_TOPIC = re.compile(r"^/uav(\d+)/(.+)$")


def traffic(path: Path) -> dict:
    """Per-topic counts, sizes and rates of the bag at ``path``."""
    count: dict[str, int] = defaultdict(int)
    size: dict[str, int] = defaultdict(int)
    odom_stamps = []
    with AnyReader([path]) as bag:
        for connection, stamp_ns, raw in bag.messages():
            count[connection.topic] += 1
            size[connection.topic] += len(raw)
            if connection.topic.endswith("/odom"):
                odom_stamps.append(stamp_ns)
    if not odom_stamps:
        raise SystemExit(f"bag_traffic: error: {path}: no /uav<i>/odom messages")
    span_s = max((max(odom_stamps) - min(odom_stamps)) / 1e9, 1e-9)
    topics = {t: {"messages": count[t], "mean_bytes": size[t] / count[t], "rate_hz": count[t] / span_s,
                  "bandwidth_bps": 8 * size[t] / span_s} for t in sorted(count)}
    per_uav: dict[str, list[dict]] = defaultdict(list)
    uavs = set()
    for topic, stats in topics.items():
        m = UAV_TOPIC.match(topic)
        if m:
            uavs.add(int(m.group(1)))
            per_uav[m.group(2)].append(stats)
    n = max(len(uavs), 1)
    uav_topics = {name: {"rate_hz": sum(s["rate_hz"] for s in v) / n,
                         "bandwidth_bps": sum(s["bandwidth_bps"] for s in v) / n,
                         "mean_bytes": sum(s["mean_bytes"] for s in v) / len(v)}
                  for name, v in sorted(per_uav.items())}
    return {"bag": str(path), "flight_s": span_s, "uavs": len(uavs), "topics": topics,
            "per_uav": uav_topics,
            "per_uav_total": {"rate_hz": sum(v["rate_hz"] for v in uav_topics.values()),
                              "bandwidth_bps": sum(v["bandwidth_bps"] for v in uav_topics.values())}}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("bag", type=Path)
    p.add_argument("--json", type=Path, help="write the figures here")
    args = p.parse_args(argv)
    if not (args.bag / "metadata.yaml").is_file():
        print(f"bag_traffic: error: {args.bag}: not a rosbag2 bag (no metadata.yaml)", file=sys.stderr)
        return 2
    t = traffic(args.bag)
    print(f"{t['bag']}: {t['uavs']} UAVs, {t['flight_s']:.1f} s of flight")
    print(f"  {'topic':<28} {'messages':>8} {'bytes':>7} {'rate Hz':>8} {'kbit/s':>8}")
    for topic, s in t["topics"].items():
        print(f"  {topic:<28} {s['messages']:>8} {s['mean_bytes']:>7.0f} {s['rate_hz']:>8.2f} "
              f"{s['bandwidth_bps'] / 1e3:>8.2f}")
    print("  per UAV (mean over the UAVs): " + ", ".join(
        f"{name} {v['rate_hz']:.2f} Hz x {v['mean_bytes']:.0f} B" for name, v in t["per_uav"].items()))
    total = t["per_uav_total"]
    print(f"  per UAV total: {total['rate_hz']:.1f} messages/s, {total['bandwidth_bps'] / 1e3:.1f} kbit/s")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(t, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
