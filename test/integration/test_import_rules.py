"""Import rules of the architecture (no ROS processes). The layers, bottom to top:

    uav_msgs_py (contract) <- uav_cellular_model (radio) <- uav_sim_world (world)
                                                         <- uav_nav_policy (navigator)
    uav_harness (evaluation, training entry points, planner, oracle, model cards) on top of both
    uav_bringup (the launch plan) on top: it names executables and parameters, imports no node

- The policy package never imports the simulator package: a policy sees the world only through
  topics, so a real autopilot bridge can replace the sim. Checked statically (AST scan of every
  file under src/uav_nav_policy, including dynamic imports by name) and dynamically (importing
  every policy module, the node included, loads no uav_sim_world module).
- The simulator package imports neither the navigator nor torch (AST scan, and importing the
  world and the sim node loads neither).
- The policy node loads neither the simulator nor any training module, and uav_nav_policy's folders
  import downwards only: node -> policies -> networks; training -> policies, networks.
- The MAVLink bridge (uav_mavlink_bridge) imports neither the simulator nor the navigator: it
  takes the simulator's place for real or emulated vehicles (AST scan).
- Core modules never import rclpy; only the ROS adapters do. The launch plan is core too.
"""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
POLICY_SRC = ROOT / "src" / "uav_nav_policy"
SIM_SRC = ROOT / "src" / "uav_sim_world"
FORBIDDEN = "uav_sim_world"
ROS_ADAPTERS = {
    "uav_msgs_py": {"qos", "incoming", "outgoing", "params", "node_main", "origins", "command_inputs",
                    "sourced_subscription"},
    "uav_cellular_model": {"cellular_node"},
    "uav_nav_policy": {"policy_node", "policy_container", "policy_params",
                       "peer_discovery", "health_reports"},
    "uav_sim_world": {"sim_world_node", "referee_node"},
    "uav_bringup": set(),
    "uav_flight_data": {"recorder_node"},
    "uav_mavlink_bridge": {"bridge_node"},
}


def _forbidden(name: str | None, package: str = FORBIDDEN) -> bool:
    return bool(name) and (name == package or name.startswith(package + "."))


def imports_of(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every import in a file, including importlib / __import__ by literal name."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            found.append((node.lineno, node.module or ""))
        elif isinstance(node, ast.Call):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if name in ("import_module", "__import__") and node.args \
                    and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
                found.append((node.lineno, node.args[0].value))
    return found


def loaded_after_importing(modules: list[str], roots: tuple[str, ...] = (), prefix: str = "") -> list[str]:
    """The modules a fresh interpreter has loaded after importing ``modules``, of those whose top
    package is in ``roots`` or whose name starts with ``prefix`` (a subprocess: nothing this test
    process imported counts)."""
    code = ("import importlib, sys\n"
            f"for m in {modules!r}:\n"
            "    importlib.import_module(m)\n"
            f"print(','.join(sorted(m for m in sys.modules if m.split('.')[0] in {roots!r}"
            f" or ({prefix!r} and (m == {prefix!r} or m.startswith({prefix!r} + '.'))))))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "MPLBACKEND": "Agg"})
    assert out.returncode == 0, out.stderr
    return [m for m in out.stdout.strip().split(",") if m]


def test_scanner_catches_every_import_form(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import os\nimport uav_sim_world.world\nfrom uav_sim_world import cases\n"
                   "def f():\n    import importlib\n    importlib.import_module('uav_sim_world.cases')\n"
                   "    __import__('uav_sim_world')\n")
    hits = [m for _, m in imports_of(bad) if _forbidden(m)]
    assert len(hits) == 4


def test_policy_package_does_not_import_the_simulator():
    files = sorted(POLICY_SRC.rglob("*.py"))
    assert any(f.name == "policy_node.py" for f in files)
    offenders = [f"{f.relative_to(ROOT)}:{line}: {mod}" for f in files
                 for line, mod in imports_of(f) if _forbidden(mod)]
    assert not offenders, "uav_nav_policy imports the simulator:\n" + "\n".join(offenders)


def test_simulator_package_imports_neither_the_navigator_nor_torch():
    files = sorted(SIM_SRC.rglob("*.py"))
    offenders = [f"{f.relative_to(ROOT)}:{line}: {mod}" for f in files for line, mod in imports_of(f)
                 if _forbidden(mod, "uav_nav_policy") or _forbidden(mod, "torch")
                 or _forbidden(mod, "uav_harness")]
    assert not offenders, "uav_sim_world imports a layer above it:\n" + "\n".join(offenders)


def test_importing_the_world_and_the_sim_node_loads_neither_navigator_nor_torch():
    pytest.importorskip("rclpy")
    loaded = loaded_after_importing(["uav_sim_world.world", "uav_sim_world.sim_world_node"],
                                    roots=("uav_nav_policy", "torch", "uav_harness"))
    assert loaded == [], f"loaded: {loaded}"


def _modules(package: str) -> list[str]:
    """Every module of a package, its subpackages' included (``uav_nav_policy.node.policy_node``)."""
    src = ROOT / "src" / package / package
    return sorted(".".join((package, *p.relative_to(src).with_suffix("").parts))
                  for p in src.rglob("*.py") if p.stem != "__init__")


def test_importing_every_policy_module_loads_no_simulator_module():
    pytest.importorskip("rclpy")
    loaded = loaded_after_importing(_modules("uav_nav_policy"), prefix="uav_sim_world")
    assert loaded == [], f"loaded: {loaded}"


def test_core_modules_do_not_import_rclpy():
    core = [m for pkg, adapters in ROS_ADAPTERS.items() for m in _modules(pkg)
            if m.split(".")[-1] not in adapters and not m.endswith("_cli")]
    loaded = loaded_after_importing(core, roots=("rclpy", "rcl_interfaces"))
    assert loaded == [], f"core modules pulled in: {loaded}"


def test_policy_node_loads_no_training_module():
    pytest.importorskip("rclpy")
    loaded = loaded_after_importing(["uav_nav_policy.node.policy_node", "uav_nav_policy.node.policy_container"],
                                    prefix="uav_nav_policy.training")
    assert loaded == [], f"the policy node loads training: {loaded}"


FOLDER_RULES = {  # uav_nav_policy's folders: which of the others each may not import
    "networks": ("node", "policies", "training"),
    "policies": ("node", "training"),
    "node": ("training",),
    "training": ("node",),
}


def test_the_policy_packages_folders_import_only_downwards():
    """node -> policies -> networks; training -> policies, networks; nothing -> training."""
    src = POLICY_SRC / "uav_nav_policy"
    assert {p.name for p in src.iterdir() if (p / "__init__.py").is_file()} == set(FOLDER_RULES)
    assert not [p.name for p in src.glob("*.py") if p.name != "__init__.py"], "a module outside the folders"
    offenders = []
    for folder, banned in FOLDER_RULES.items():
        for f in sorted((src / folder).rglob("*.py")):
            offenders += [f"{f.relative_to(ROOT)}:{line}: {mod}" for line, mod in imports_of(f)
                          for b in banned if _forbidden(mod, f"uav_nav_policy.{b}")]
    assert not offenders, "an import against the folders' order:\n" + "\n".join(offenders)


def test_the_launch_plan_imports_no_node_and_no_heavy_layer():
    loaded = loaded_after_importing(["uav_bringup.plan"], roots=(
        "rclpy", "torch", "uav_nav_policy", "uav_sim_world", "uav_cellular_model"))
    assert loaded == [], f"the plan loads: {loaded}"


def test_bridge_package_imports_neither_the_simulator_nor_the_navigator():
    """The MAVLink bridge takes the simulator's place: it must not lean on it (or on a policy)."""
    files = sorted((ROOT / "src" / "uav_mavlink_bridge").rglob("*.py"))
    assert any(f.name == "bridge_node.py" for f in files)
    offenders = [f"{f.relative_to(ROOT)}:{line}: {mod}" for f in files for line, mod in imports_of(f)
                 if _forbidden(mod, "uav_sim_world") or _forbidden(mod, "uav_nav_policy")
                 or _forbidden(mod, "uav_harness") or _forbidden(mod, "torch")]
    assert not offenders, "uav_mavlink_bridge imports the simulator or the navigator:\n" + "\n".join(offenders)
