"""Coverage trends of the shipped scenarios (Section VI-D) and the ``uav-coverage`` command."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from uav_msgs_py.scenario import load_scenario
from uav_cellular_model.coverage import coverage_map
from uav_cellular_model.coverage_cli import main
from uav_cellular_model.radio import RadioModel, to_db

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
JSON_KEYS = {"scenario", "altitude_m", "resolution_m", "covered_fraction",
             "sinr_db_p10", "sinr_db_p50", "sinr_db_p90"}


def fraction(name: str, threshold_db: float | None = None, resolution_m: float = 4.0) -> float:
    scen = load_scenario(name)
    if threshold_db is not None:
        scen = dataclasses.replace(
            scen, radio=dataclasses.replace(scen.radio, sinr_threshold_db=threshold_db))
    return coverage_map(scen, resolution_m=resolution_m).covered_fraction


def test_paper_covered_fraction_in_range():
    # G_m = 15 dB (the learned-navigator issue): 89 % of the area is covered at -3 dB
    assert 0.85 < fraction("paper") < 0.93


@pytest.mark.parametrize("threshold_db", [-3.0, -4.0])
def test_coverage_shrinks_with_altitude_and_wider_tilted_beams(threshold_db):
    # Sec. VI-D: H_V = 100 m shrinks the zones; tilt 15 / 3 dB 35 deg shrinks them further.
    # The shipped h100 and tilt15 use the section's T_s = -4 dB, so compare at one threshold.
    paper, h100, tilt15 = (fraction(n, threshold_db) for n in ("paper", "h100", "tilt15"))
    assert h100 < paper
    assert tilt15 < h100


def test_lower_threshold_covers_more():
    for name in ("paper", "h100", "tilt15"):
        assert fraction(name, -4.0) > fraction(name, -3.0)


def test_section_vi_d_scenarios_use_its_threshold():
    assert load_scenario("h100").radio.sinr_threshold_db == -4.0
    assert load_scenario("tilt15").radio.sinr_threshold_db == -4.0


def test_coverage_map_matches_radio_model_and_threshold():
    scen = load_scenario("paper")
    cov = coverage_map(scen, resolution_m=10.0)
    assert cov.sinr_db.shape == (len(cov.ys), len(cov.xs)) == (30, 40)
    xy = np.stack(np.meshgrid(cov.xs, cov.ys), axis=-1)
    assert np.allclose(cov.sinr_db, to_db(RadioModel(scen).sinr(xy)[0]))
    assert np.array_equal(cov.covered, cov.sinr_db >= -3.0)
    assert np.array_equal(cov.is_covered(xy), cov.covered)


def test_obstacles_do_not_change_the_radio():
    assert fraction("obstacles") == fraction("paper")


def test_cli_writes_json_and_png(tmp_path, capsys):
    out_json = tmp_path / "nested" / "dir" / "paper.json"
    out_png = tmp_path / "img" / "paper.png"
    rc = main(["--scenario", "paper", "--resolution", "5", "--json", str(out_json),
               "--png", str(out_png)])
    assert rc == 0
    data = json.loads(out_json.read_text())
    assert set(data) == JSON_KEYS
    assert data["scenario"] == "paper"
    assert data["altitude_m"] == 50.0 and data["resolution_m"] == 5.0
    assert 0.85 < data["covered_fraction"] < 0.93
    assert data["sinr_db_p10"] < data["sinr_db_p50"] < data["sinr_db_p90"]
    assert out_png.read_bytes()[:8] == PNG_MAGIC
    table = capsys.readouterr().out
    assert "covered fraction" in table and f"{data['covered_fraction']:.4f}" in table
    assert "12 of 12" in table


def test_cli_altitude_override_and_switched_off_count(tmp_path, capsys):
    out_json = tmp_path / "de1.json"
    assert main(["--scenario", "de1", "--altitude", "100", "--resolution", "5",
                 "--json", str(out_json)]) == 0
    data = json.loads(out_json.read_text())
    assert data["altitude_m"] == 100.0
    assert "10 of 12" in capsys.readouterr().out


def test_cli_malformed_scenario_returns_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("extends: paper\nradio: {tilt_deg: abc}\n")
    assert main(["--scenario", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("uav-coverage: error: ")
    assert str(bad) in err and "radio.tilt_deg" in err
    assert "Traceback" not in err


def test_cli_unknown_scenario_and_bad_arguments(capsys):
    assert main(["--scenario", "no_such_world"]) == 2
    err = capsys.readouterr().err
    assert "uav-coverage: error:" in err and "paper" in err
    assert main(["--scenario", "paper", "--resolution", "-1"]) == 2
    assert main([]) == 2


def test_draw_coverage_is_composable():
    from matplotlib.colors import to_rgba
    from matplotlib.figure import Figure

    from uav_cellular_model.plotting import OFF_GBS_COLOR, draw_coverage

    scen = load_scenario("de1")
    cov = coverage_map(scen, resolution_m=10.0)
    fig = Figure()
    ax = fig.add_subplot()
    assert draw_coverage(ax, scen, cov, legend=False) is ax
    ax.scatter([10.0, 20.0], [10.0, 20.0], label="UAV 0")
    labels = ax.get_legend_handles_labels()[1]
    assert labels[0].startswith("covered") and "GBS" in labels and "GBS (switched off)" in labels
    assert labels[-1] == "UAV 0"
    (off,) = [c for c in ax.collections if c.get_label() == "GBS (switched off)"]
    assert len(off.get_offsets()) == 2
    assert tuple(off.get_facecolor()[0]) == to_rgba(OFF_GBS_COLOR)
    assert ax.get_xlim() == (0.0, 400.0) and ax.get_ylim() == (0.0, 300.0)
    assert ax.get_aspect() == 1.0
