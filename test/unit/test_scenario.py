"""Scenario files: the shipped ones load, ``extends``/``null`` work, errors name file and field."""

from __future__ import annotations

import copy
import dataclasses
import math
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uav_msgs_py.scenario import ScenarioError, available_scenarios, load_scenario

SHIPPED = ("autopilot", "de1", "de2", "de3", "h100", "obstacles", "paper", "tilt15")


def paper_raw() -> dict:
    text = (resources.files("uav_msgs_py.scenarios") / "paper.yaml").read_text()
    return yaml.safe_load(text)


def write(path: Path, data) -> Path:
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def expect_error(path: Path, *fragments: str) -> str:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert str(path) in msg, msg
    for fragment in fragments:
        assert fragment in msg, msg
    return msg


def test_shipped_list():
    assert tuple(available_scenarios()) == SHIPPED


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_scenario_loads(name):
    scen = load_scenario(name)
    assert scen.name == name
    assert scen.gbs_xy.shape == (12, 2) and scen.gbs_active.dtype == bool
    assert scen.obstacles.shape[1] == 3
    assert scen.timing.check_every * scen.timing.step_s == pytest.approx(
        scen.timing.connectivity_window_s)
    inside = ((scen.gbs_xy[:, 0] >= scen.area.x_min) & (scen.gbs_xy[:, 0] <= scen.area.x_max)
              & (scen.gbs_xy[:, 1] >= scen.area.y_min) & (scen.gbs_xy[:, 1] <= scen.area.y_max))
    assert inside.all()


def test_de1_has_exactly_two_gbs_off():
    de1, paper = load_scenario("de1"), load_scenario("paper")
    assert int((~de1.gbs_active).sum()) == 2
    assert list(np.flatnonzero(~de1.gbs_active)) == [5, 6]
    assert np.array_equal(de1.gbs_xy, paper.gbs_xy)
    assert de1.active_gbs_xy.shape == (10, 2)
    assert paper.gbs_active.all()


def test_section_vi_d_variants_change_only_their_fields():
    paper, h100, tilt15 = (load_scenario(n) for n in ("paper", "h100", "tilt15"))
    vi_d = dataclasses.replace(paper.radio, sinr_threshold_db=-4.0)
    assert h100.uav.altitude_m == 100.0 and h100.radio == vi_d
    assert (tilt15.radio.tilt_deg, tilt15.radio.beamwidth_3db_deg) == (15.0, 35.0)
    assert tilt15.uav == paper.uav
    assert np.array_equal(h100.gbs_xy, paper.gbs_xy)


def test_extends_overrides_and_inherits(tmp_path):
    child = write(tmp_path / "child.yaml",
                  "extends: paper\nname: child\nuav: {altitude_m: 80.0}\n"
                  "obstacles: [{x: 10.0, y: 20.0, radius_m: 5.0}]\n")
    scen, paper = load_scenario(child), load_scenario("paper")
    assert scen.name == "child" and scen.source == str(child)
    assert scen.uav.altitude_m == 80.0
    assert scen.uav.max_speed_mps == paper.uav.max_speed_mps      # sibling inherited
    assert scen.radio == paper.radio
    assert scen.obstacles.tolist() == [[10.0, 20.0, 5.0]]


def test_extends_relative_path_chain(tmp_path):
    write(tmp_path / "base.yaml", "extends: paper\nname: base\nuav: {altitude_m: 70.0}\n")
    leaf = write(tmp_path / "leaf.yaml", "extends: base.yaml\nname: leaf\nradio: {tilt_deg: 12.0}\n")
    scen = load_scenario(leaf)
    assert (scen.uav.altitude_m, scen.radio.tilt_deg) == (70.0, 12.0)


def test_extends_circular(tmp_path):
    write(tmp_path / "a.yaml", "extends: b.yaml\n")
    write(tmp_path / "b.yaml", "extends: a.yaml\n")
    expect_error(tmp_path / "a.yaml", "extends", "circular")


def test_null_removes_an_inherited_field(tmp_path):
    # an optional field falls back to its default ...
    scen = load_scenario(write(tmp_path / "n1.yaml",
                               "extends: obstacles\nobstacles: null\nmin_start_goal_distance_m: null\n"))
    assert scen.obstacles.shape == (0, 3) and scen.min_start_goal_distance_m == 150.0
    # ... a whole sub-tree can be swapped (grid -> positions) ...
    scen = load_scenario(write(tmp_path / "n2.yaml",
                               "extends: paper\nradio: {observed_gbs: 2}\n"
                               "gbs: {grid: null, positions: [[1, 2], [3, 4]]}\n"))
    assert scen.gbs_xy.tolist() == [[1.0, 2.0], [3.0, 4.0]]
    # ... and a required one becomes missing.
    expect_error(write(tmp_path / "n3.yaml", "extends: paper\nradio: {noise_power_w: null}\n"),
                 "'radio.noise_power_w'", "missing")


def test_error_missing_field(tmp_path):
    raw = paper_raw()
    del raw["uav"]["max_speed_mps"]
    expect_error(write(tmp_path / "missing.yaml", raw), "'uav.max_speed_mps'", "missing")
    raw = paper_raw()
    del raw["timing"]
    expect_error(write(tmp_path / "missing2.yaml", raw), "'timing'")


def test_error_wrong_type(tmp_path):
    raw = paper_raw()
    raw["uav"]["max_speed_mps"] = "fast"
    expect_error(write(tmp_path / "type.yaml", raw), "'uav.max_speed_mps'", "'fast'")
    raw = paper_raw()
    raw["radio"]["measurements"] = 2.5
    expect_error(write(tmp_path / "type2.yaml", raw), "'radio.measurements'", "integer")
    raw = paper_raw()
    raw["radio"] = [1, 2]
    expect_error(write(tmp_path / "type3.yaml", raw), "'radio'", "mapping")


def test_error_unknown_field(tmp_path):
    expect_error(write(tmp_path / "unk.yaml", "extends: paper\nradio: {colour: blue}\n"),
                 "'radio.colour'", "unknown field")
    expect_error(write(tmp_path / "unk2.yaml", "extends: paper\nweather: sunny\n"),
                 "'weather'", "unknown field")


def test_error_switched_off_out_of_range(tmp_path):
    expect_error(write(tmp_path / "off.yaml", "extends: paper\ngbs: {switched_off: [3, 12]}\n"),
                 "'gbs.switched_off'", "12", "out of range")
    expect_error(write(tmp_path / "off2.yaml", "extends: paper\ngbs: {switched_off: [-1]}\n"),
                 "'gbs.switched_off'")
    expect_error(write(tmp_path / "off3.yaml", "extends: paper\ngbs: {switched_off: 5}\n"),
                 "'gbs.switched_off'")


def test_error_connectivity_window_not_multiple_of_step(tmp_path):
    expect_error(write(tmp_path / "win.yaml",
                       "extends: paper\ntiming: {step_s: 0.5, connectivity_window_s: 1.7}\n"),
                 "'timing.connectivity_window_s'", "multiple")


def test_error_grid_and_positions_both_given(tmp_path):
    expect_error(write(tmp_path / "both.yaml", "extends: paper\ngbs: {positions: [[1, 2]]}\n"),
                 "'gbs.grid'", "exactly one")


def test_error_no_such_scenario_lists_shipped():
    with pytest.raises(ScenarioError) as info:
        load_scenario("atlantis")
    msg = str(info.value)
    assert "atlantis" in msg
    for name in SHIPPED:
        assert name in msg
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario("/nonexistent/dir/world.yaml")


def test_error_invalid_yaml(tmp_path):
    expect_error(write(tmp_path / "broken.yaml", "name: x\nradio: [unclosed\n"), "not valid YAML")
    expect_error(write(tmp_path / "list.yaml", "- 1\n- 2\n"), "mapping")


# Fields read with ``positive``: any non-number, non-finite or <= 0 value must be rejected.
POSITIVE_FIELDS = ("radio.noise_power_w", "radio.beamwidth_3db_deg", "radio.pathloss_exponent",
                   "uav.altitude_m", "uav.max_speed_mps", "uav.radius_m", "timing.step_s",
                   "timing.connectivity_window_s")

garbage = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=12),
    st.floats(allow_nan=True, allow_infinity=True).filter(lambda v: not (math.isfinite(v) and v > 0)),
    st.integers(max_value=0),
    st.lists(st.integers(), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(field=st.sampled_from(POSITIVE_FIELDS), value=garbage)
def test_property_garbage_numeric_value_gives_scenario_error_naming_field(field, value):
    section, key = field.split(".")
    raw = paper_raw()
    if value is None:
        del raw[section][key]       # what an inherited ``null`` does
    else:
        raw[section][key] = copy.deepcopy(value)
    with tempfile.TemporaryDirectory() as tmp:
        path = write(Path(tmp) / "garbage.yaml", raw)
        try:
            load_scenario(path)
        except ScenarioError as exc:
            msg = str(exc)
            assert str(path) in msg
            assert f"'{field}'" in msg, msg
        else:
            pytest.fail(f"{field} = {value!r} was accepted")
