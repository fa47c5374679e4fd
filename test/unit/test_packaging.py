"""Packaging checks: ament_python layout of src/<pkg> and the develop prefix.

The develop prefix (.venv/ament_prefix) is built by scripts/ament_prefix.sh,
which scripts/bootstrap.sh runs; it mirrors `colcon build --symlink-install`
so ament_index_python resolves <prefix>/lib/<pkg>/<exe>.
"""
import configparser
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PREFIX = ROOT / '.venv' / 'ament_prefix'

EXPECTED_EXECUTABLES = {
    'uav_msgs_py': {},
    'uav_cellular_model': {
        'uav-coverage': 'uav_cellular_model.coverage_cli:main',
        'uav-scenario': 'uav_cellular_model.scenario_cli:main',
        'cellular_node': 'uav_cellular_model.cellular_node:main',
    },
    'uav_nav_policy': {
        'policy_node': 'uav_nav_policy.node.policy_node:main',
        'policy_container': 'uav_nav_policy.node.policy_container:main',
    },
    'uav_sim_world': {
        'sim_world_node': 'uav_sim_world.sim_world_node:main',
        'referee_node': 'uav_sim_world.referee_node:main',
    },
    'uav_harness': {
        'uav-eval': 'uav_harness.eval_cli:main',
        'uav-train': 'uav_harness.train_cli:main',
        'uav-adapt': 'uav_harness.adapt_cli:main',
        'uav-export': 'uav_harness.export_cli:main',
    },
    'uav_bringup': {
        'uav-launch': 'uav_bringup.cli:main',
        'launch': 'uav_bringup.cli:main',
    },
    'uav_flight_data': {
        'flight_recorder': 'uav_flight_data.recorder_node:main',
        'uav-analyze': 'uav_flight_data.analyze_cli:main',
    },
    'uav_mavlink_bridge': {
        'mavlink_bridge': 'uav_mavlink_bridge.bridge_node:main',
        'mavlink_vehicle_emulator': 'uav_mavlink_bridge.emulator_cli:main',
    },
}
NODE_PACKAGES = {'uav_msgs_py', 'uav_cellular_model', 'uav_nav_policy', 'uav_sim_world', 'uav_flight_data',
                 'uav_mavlink_bridge'}
"""Packages whose code runs inside ROS processes (the harness runs the batched core only)."""
PACKAGES = sorted(EXPECTED_EXECUTABLES)
EXES = [(p, e) for p in PACKAGES for e in sorted(EXPECTED_EXECUTABLES[p])]


@pytest.mark.parametrize('pkg', PACKAGES)
def test_package_xml_is_format3_ament_python(pkg):
    root = ET.parse(ROOT / 'src' / pkg / 'package.xml').getroot()
    assert root.tag == 'package'
    assert root.get('format') == '3'
    assert root.findtext('name') == pkg
    assert root.findtext('license') == 'Apache-2.0'
    maint = root.find('maintainer')
    assert maint is not None and maint.text == 'UAV Nav Team'
    assert maint.get('email') == 'team@example.com'
    assert root.findtext('export/build_type') == 'ament_python'
    deps = {e.text for e in root.findall('exec_depend')}
    assert ('rclpy' in deps) == (pkg in NODE_PACKAGES)
    if pkg != 'uav_msgs_py':
        assert 'uav_msgs_py' in deps


@pytest.mark.parametrize('pkg', PACKAGES)
def test_setup_cfg_script_dirs(pkg):
    cfg = configparser.ConfigParser(interpolation=None)
    cfg.read(ROOT / 'src' / pkg / 'setup.cfg')
    assert cfg.get('develop', 'script_dir') == f'$base/lib/{pkg}'
    assert cfg.get('install', 'install_scripts') == f'$base/lib/{pkg}'


@pytest.mark.parametrize('pkg', PACKAGES)
def test_resource_marker_and_python_package(pkg):
    assert (ROOT / 'src' / pkg / 'resource' / pkg).is_file()
    assert (ROOT / 'src' / pkg / pkg / '__init__.py').is_file()


@pytest.mark.parametrize('pkg', PACKAGES)
def test_setup_py_declares_console_scripts(pkg):
    text = (ROOT / 'src' / pkg / 'setup.py').read_text()
    declared = dict(re.findall(r"'([\w.-]+)\s*=\s*([\w.]+:[\w.]+)'", text))
    assert declared == EXPECTED_EXECUTABLES[pkg]


@pytest.fixture
def ament_env(monkeypatch):
    ament_index_python = pytest.importorskip('ament_index_python')
    assert (PREFIX / 'share' / 'ament_index').is_dir(), (
        f'{PREFIX} missing: run bash scripts/bootstrap.sh')
    paths = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if not any(Path(p).resolve() == PREFIX.resolve() for p in paths):
        monkeypatch.setenv('AMENT_PREFIX_PATH', os.pathsep.join([str(PREFIX)] + paths))
    return ament_index_python


@pytest.mark.parametrize('pkg', PACKAGES)
def test_ament_index_resolves_package(ament_env, pkg):
    prefix = Path(ament_env.get_package_prefix(pkg))
    assert prefix.resolve() == PREFIX.resolve()
    share = Path(ament_env.get_package_share_directory(pkg))
    assert (share / 'package.xml').is_file()
    assert pkg in ament_env.get_packages_with_prefixes()


@pytest.mark.parametrize('pkg,exe', EXES)
def test_ament_executable_resolves(ament_env, pkg, exe):
    path = Path(ament_env.get_package_prefix(pkg)) / 'lib' / pkg / exe
    assert path.is_file(), path
    assert os.access(path, os.X_OK), path
    text = path.read_text()
    interpreter = text.splitlines()[0][2:].strip()
    assert os.access(interpreter, os.X_OK), interpreter
    module, func = EXPECTED_EXECUTABLES[pkg][exe].split(':')
    assert f'from {module} import {func.split(".")[0]}' in text


@pytest.mark.parametrize('pkg,exe', EXES)
def test_console_script_on_venv_path(pkg, exe):
    venv_bin = ROOT / '.venv' / 'bin'
    if not venv_bin.is_dir():
        pytest.skip('no .venv (run bash scripts/bootstrap.sh)')
    assert os.access(venv_bin / exe, os.X_OK), venv_bin / exe


def test_bringup_data_is_installed_where_ros2_launch_finds_it(ament_env):
    share = Path(ament_env.get_package_share_directory('uav_bringup'))
    assert (share / 'launch' / 'sim.launch.py').is_file()
    assert (share / 'config' / 'stack.params.yaml').is_file()
    assert (share / 'rviz' / 'uav_stack.rviz').is_file()


@pytest.mark.parametrize('pkg', PACKAGES)
def test_package_data_names_only_files_the_package_has(pkg):
    text = (ROOT / 'src' / pkg / 'setup.py').read_text()
    found = re.search(r"package_data=\{package_name: \[(.*?)\]\}", text)
    for pattern in re.findall(r"'([^']+)'", found.group(1)) if found else []:
        assert list((ROOT / 'src' / pkg / pkg).glob(pattern)), f"{pkg}: package_data {pattern!r} matches nothing"
