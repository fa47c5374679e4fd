#!/usr/bin/env python3
"""Regenerate the shipped-scenario table of docs/scenarios.md from the scenario files.

Covered fractions are at -3 dB and -4 dB on the 2 m raster at each scenario's altitude; SINR
percentiles at the scenario's own settings. Rewrites the table in place.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

from uav_msgs_py.scenario import available_scenarios, load_scenario
from uav_cellular_model.coverage import coverage_map

DOC = Path(__file__).resolve().parents[1] / "docs/scenarios.md"
HEADER = ("| name | description | active GBSs | T_s (dB) | covered at −3 dB | covered at −4 dB "
          "| SINR p10 / p50 / p90 (dB) |\n|---|---|---|---|---|---|---|\n")


def at_threshold(scenario, threshold_db: float) -> float:
    radio = dataclasses.replace(scenario.radio, sinr_threshold_db=threshold_db)
    return coverage_map(dataclasses.replace(scenario, radio=radio)).covered_fraction


def main() -> None:
    rows = []
    for name in available_scenarios():
        s = load_scenario(name)
        p = coverage_map(s).percentiles_db()
        rows.append(f"| `{name}` | {s.description} | {int(s.gbs_active.sum())} | {s.radio.sinr_threshold_db:g} | "
                    f"{at_threshold(s, -3.0):.3f} | {at_threshold(s, -4.0):.3f} | "
                    f"{p['sinr_db_p10']:.2f} / {p['sinr_db_p50']:.2f} / {p['sinr_db_p90']:.2f} |\n")
    text = DOC.read_text()
    table = re.compile(r"^\| name \|[^\n]*\n(?:\|[^\n]*\n)+", re.M)
    DOC.write_text(table.sub(lambda _: HEADER + "".join(rows), text, count=1))
    print(f"updated {DOC}")


if __name__ == "__main__":
    main()
