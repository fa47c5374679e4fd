"""``uav-scenario from-cells``: real-format base-station lists into scenarios (cell_sites.py)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from pyproj import Geod

from uav_msgs_py.scenario import load_scenario
from uav_cellular_model.cell_sites import (OPENCELLID_COLUMNS, LocalProjection, read_cells,
                                           sites_in_area)
from uav_cellular_model.radio import RadioModel
from uav_cellular_model.scenario_cli import main

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "cells" / "example_opencellid.csv"
CENTER = (48.1374, 11.5755)
M_PER_DEG_LAT = 111_132.0


def opencellid_rows(sites: list[tuple[float, float]], sectors: int = 3, radio: str = "LTE",
                    seed: int = 0) -> list[str]:
    """OpenCellID rows: ``sectors`` cells a few metres apart at each (east, north) offset in metres."""
    rng = np.random.default_rng(seed)
    rows = []
    for s, (east, north) in enumerate(sites):
        for k in range(sectors):
            e, n = east + rng.normal(0, 3), north + rng.normal(0, 3)
            lat = CENTER[0] + n / M_PER_DEG_LAT
            lon = CENTER[1] + e / (M_PER_DEG_LAT * np.cos(np.radians(CENTER[0])))
            rows.append(f"{radio},262,1,4000,{100 * s + k},0,{lon:.7f},{lat:.7f},1000,10,1,0,0,0")
    return rows


def write(path: Path, lines: list[str]) -> Path:
    path.write_text("\n".join(lines) + "\n")
    return path


def run(tmp_path: Path, cells: Path, *extra: str, size: str = "1000x800") -> tuple[int, Path]:
    out = tmp_path / "out" / "site.yaml"
    code = main(["from-cells", str(cells), "--center", f"{CENTER[0]},{CENTER[1]}", "--size", size,
                 "--out", str(out), *extra])
    return code, out


GRID = [(x, y) for x in (-300.0, -100.0, 100.0, 300.0) for y in (-250.0, 0.0, 250.0)]


def test_one_gbs_per_site_inside_the_area_and_the_outside_ones_counted(tmp_path, capsys):
    outside = [(900.0, 0.0), (0.0, -700.0)]
    cells = write(tmp_path / "cells.csv",
                  [",".join(OPENCELLID_COLUMNS)] + opencellid_rows(GRID + outside, sectors=3))
    code, out = run(tmp_path, cells)
    printed = capsys.readouterr().out
    assert code == 0
    scenario = load_scenario(out)
    assert len(scenario.gbs_xy) == len(GRID)
    assert "outside the area  6 cells dropped" in printed
    assert f"GBSs              {len(GRID)}" in printed and "covered fraction" in printed
    assert out.with_suffix(".png").read_bytes()[:4] == b"\x89PNG"
    assert (scenario.area.x_max, scenario.area.y_max) == (1000.0, 800.0)
    # x east, y north, origin at the south-west corner: the grid's offsets from the centre
    expected = np.array(GRID) + [500.0, 400.0]
    nearest = np.min(np.hypot(*(scenario.gbs_xy[:, None] - expected[None]).T), axis=0)
    assert nearest.max() < 6.0


def test_pairwise_distances_match_the_geodesic_ones(tmp_path):
    rng = np.random.default_rng(3)
    lat = CENTER[0] + rng.uniform(-0.02, 0.02, 40)
    lon = CENTER[1] + rng.uniform(-0.03, 0.03, 40)
    xy = LocalProjection(*CENTER, 6000.0, 5000.0).to_map(lat, lon)
    geod = Geod(ellps="WGS84")
    i, j = np.triu_indices(len(lat), 1)
    _, _, geodesic = geod.inv(lon[i], lat[i], lon[j], lat[j])
    planar = np.hypot(*(xy[i] - xy[j]).T)
    assert np.all(np.abs(planar - geodesic) <= 0.5 + 1e-3 * geodesic)


def test_headerless_opencellid_and_the_radio_filter(tmp_path, capsys):
    rows = opencellid_rows(GRID[:8], radio="LTE") + opencellid_rows(GRID[8:], radio="GSM", seed=1)
    cells = write(tmp_path / "262.csv", rows)
    code, out = run(tmp_path, cells, "--radio", "LTE,NR")
    assert code == 0, capsys.readouterr().err
    assert len(load_scenario(out).gbs_xy) == 8
    assert "radio filter      LTE,NR: 12 cells dropped" in capsys.readouterr().out


def test_per_site_heights_and_tilts_reach_the_radio_model(tmp_path):
    lines = ["lat,lon,height_m,tilt_deg"]
    for k, (east, north) in enumerate(GRID):
        lat = CENTER[0] + north / M_PER_DEG_LAT
        lon = CENTER[1] + east / (M_PER_DEG_LAT * np.cos(np.radians(CENTER[0])))
        lines.append(f"{lat:.7f},{lon:.7f},{20 + k},{6 + k % 4}")
    code, out = run(tmp_path, write(tmp_path / "masts.csv", lines))
    assert code == 0
    scenario = load_scenario(out)
    order = np.argsort(scenario.gbs_height_m)
    assert np.allclose(scenario.gbs_height_m[order], 20 + np.arange(len(GRID)))
    uniform = dataclasses.replace(scenario, gbs_height_m=None, gbs_tilt_deg=None)
    probe = np.array([[500.0, 400.0], [120.0, 90.0]])
    assert not np.allclose(RadioModel(scenario).power(probe), RadioModel(uniform).power(probe))


@pytest.mark.parametrize("row, field", [
    ("LTE,262,1,4000,7,0,11.57,abc,1000,10,1,0,0,0", "lat"),
    ("LTE,262,1,4000,7,0,200.0,48.1,1000,10,1,0,0,0", "lon"),
    ("WIFI,262,1,4000,7,0,11.57,48.1,1000,10,1,0,0,0", "radio"),
])
def test_a_bad_row_is_one_line_naming_file_line_and_field_and_nothing_is_written(
        tmp_path, capsys, row, field):
    rows = [",".join(OPENCELLID_COLUMNS)] + opencellid_rows(GRID, sectors=1)
    rows.insert(5, row)
    cells = write(tmp_path / "bad.csv", rows)
    code, out = run(tmp_path, cells)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err == [err[0]] and f"{cells}:6: field '{field}'" in err[0], err
    assert "Traceback" not in err[0]
    assert not out.parent.exists() or not any(out.parent.iterdir())


def test_the_shipped_example_list_imports(tmp_path, capsys):
    code, out = run(tmp_path, EXAMPLE, "--radio", "LTE,NR")
    assert code == 0, capsys.readouterr().err
    scenario = load_scenario(out)
    assert len(scenario.gbs_xy) >= 10
    assert read_cells(EXAMPLE)[0].radio in ("LTE", "NR", "UMTS")


def test_too_few_sites_for_the_observed_gbs_count_is_a_clear_error(tmp_path, capsys):
    cells = write(tmp_path / "one.csv", [",".join(OPENCELLID_COLUMNS)] + opencellid_rows(GRID[:1]))
    code, out = run(tmp_path, cells)
    assert code == 2 and "fewer than the" in capsys.readouterr().err
    assert not out.exists()


def test_sites_merge_sectors_within_the_radius_only():
    proj = LocalProjection(*CENTER, 1000.0, 800.0)
    cells = read_cells(EXAMPLE)
    tight = sites_in_area(cells, proj, 1000.0, 800.0, merge_radius_m=0.0)
    merged = sites_in_area(cells, proj, 1000.0, 800.0)
    assert len(merged.xy) < len(tight.xy)
    assert merged.cells_read == len(cells)
