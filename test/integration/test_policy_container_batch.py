"""A container's batched decisions give the commands each UAV's policy gives alone.

Two fleets of per-UAV ``Decider``s fly the same world (no ROS): one decides every UAV alone, the
other decides all flying UAVs of a step in one ``decide_together`` call; every command must agree.
The container's flush rule is checked in-process (rclpy nodes, no spin, commands captured), and
``scripts/bench_container.py``, which builds a container the same way, still runs.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rclpy.node import Node

from ros_support import Domain
from uav_msgs_py import cdr, incoming, outgoing, topics
from uav_msgs_py.fleets import for_fleet
from uav_msgs_py.node_main import ScanBackoff
from uav_msgs_py.observation import Observation
from uav_msgs_py.outcomes import Outcome, OutcomeRow
from uav_msgs_py.scenario import load_scenario
from uav_nav_policy.policies import rltcw
from uav_nav_policy.node.batch_decider import decide_together, filter_row
from uav_nav_policy.node.decider import Decider
from uav_nav_policy.node.policy_container import DecisionBatch, InputHub
from uav_nav_policy.node.policy_node import PolicyNode
from uav_sim_world.cases import CaseGenerator
from uav_sim_world.world import BatchedWorld

ROOT = Path(__file__).resolve().parents[2]
AGENTS = 6
DENSE = 12
STEPS = 60


def own_row(obs: Observation, j: int) -> Observation:
    """UAV j's (1, 1) observation out of a (1, J) one."""
    return Observation(**{name: value if name in ("step", "time_s") else value[:, j:j + 1].copy()
                          for name, value in vars(obs).items()})


@pytest.mark.parametrize("variant,scenario_name,agents", [
    ("rltcw-sp", "paper", AGENTS), ("rltcw-sp", "obstacles", AGENTS), ("orca", "paper", AGENTS),
    ("rltcw-sp", "paper", DENSE)])  # a dense fleet: J_n 10
def test_batched_decisions_equal_separate_ones(variant, scenario_name, agents, monkeypatch):
    sc = for_fleet(load_scenario(scenario_name), agents)
    case = CaseGenerator(sc).make("circle", agents, 2_000_000)
    alone = [Decider(variant, None, sc, fallback="", fleet_size=agents) for _ in range(agents)]
    batched = [Decider(variant, None, sc, fallback="", fleet_size=agents) for _ in range(agents)]
    assert all(d.variant == variant for d in alone + batched)
    assert all(d.policy.shield is not None for d in batched if variant != "orca")
    assert all((filter_row(d) is not None) == variant.startswith("rltcw") for d in batched)
    calls = []
    real_act = rltcw.RltcwPolicy.act
    monkeypatch.setattr(rltcw.RltcwPolicy, "act",
                        lambda self, obs: calls.append(obs.shape) or real_act(self, obs))
    world = BatchedWorld(sc, [case])
    decided = 0
    while not world.done and world.step_index < STEPS:
        obs = world.observe()
        flying = np.flatnonzero(world.active[0])
        rows = [own_row(obs, j) for j in flying]
        calls.clear()
        together = decide_together([batched[j] for j in flying], rows)
        if variant.startswith("rltcw") and len(flying) > 1:
            assert calls == [(len(flying), 1)]  # one call for every flying UAV
        command = np.zeros((1, agents, 2))
        for j, row, mine in zip(flying, rows, together):
            command[0, j] = alone[j].act(row)
            np.testing.assert_allclose(mine, command[0, j], rtol=0, atol=1e-9,
                                       err_msg=f"UAV {j} at step {world.step_index}")
            decided += 1
        world.step(command)
    assert decided > agents * 30


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the bad row's NaNs
def test_a_bad_row_does_not_change_the_others():
    sc = load_scenario("paper")
    world = BatchedWorld(sc, [CaseGenerator(sc).make("circle", 3, 2_000_000)])
    rows = [own_row(world.observe(), j) for j in range(3)]
    rows[1].goal[:] = np.nan
    rows[1].neighbour_position[:] = np.inf
    out = decide_together([Decider("rltcw-sp", None, sc, fallback="", fleet_size=3) for _ in range(3)],
                          rows)
    for j in (0, 2):
        alone = Decider("rltcw-sp", None, sc, fallback="", fleet_size=3).act(rows[j])
        np.testing.assert_allclose(out[j], alone, rtol=0, atol=1e-9)


def test_container_runs_one_batch_once_no_hosted_node_owes_the_stamp():
    """In-process container (no spin, commands captured): the batch runs when the last flying
    hosted node is ready, with one policy call, and a node's next own odometry releases it."""
    sc = load_scenario("paper")
    agents, hosted = 4, 3
    world = BatchedWorld(sc, [CaseGenerator(sc).make("circle", agents, 2_000_000)])
    domain = Domain()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain.id,
               args=["--ros-args", "-p", "variant:=rltcw-sp", "-p", f"fleet_size:={agents}"])
    try:
        host = Node("policy_container", context=context)
        hub, batch = InputHub(host, ScanBackoff(10.0, 10.0)), DecisionBatch(host, 10.0)
        nodes = [PolicyNode(namespace=f"/uav{i}", input_hub=hub, batcher=batch, context=context)
                 for i in range(hosted)]
        sent: dict[int, list] = {}
        alone = [Decider("rltcw-sp", None, sc, fallback="", fleet_size=agents) for _ in range(hosted)]
        for node in nodes:
            batch.register(node.core)
            node.core.view.goal = world.goal[0, node.core.own_id].copy()
            node.now_s = lambda: world.time_s
            node.cmd_pub.publish = sent.setdefault(node.core.own_id, []).append
            for k in range(agents):
                node.core.view.add_known(k)
        calls = []
        for node in nodes:
            act = node.core.decider.act
            node.core.decider.act = lambda obs, act=act: calls.append("alone") or act(obs)

        def odometry(j: int):
            return outgoing.to_msg(outgoing.odometry(topics.uav_ns(j), world.time_s, world.position[0, j],
                                            sc.uav.altitude_m, float(world.heading[0, j]),
                                            world.velocity[0, j], 0.0, None, None))

        for step in range(3):
            obs = world.observe()
            for j in range(agents):  # own odometry first, the last peer (not hosted) last
                hub.on_odom(j, odometry(j))
                if j < agents - 1:
                    assert not any(len(sent.get(i, [])) > step for i in range(hosted))
            assert all(len(sent[i]) == step + 1 for i in range(hosted)), "one batch, all answered"
            assert not batch.entries and calls == []  # batched, not one by one
            command = np.zeros((1, agents, 2))
            for i in range(hosted):
                mine = np.array(cdr.read_twist_stamped(sent[i][-1]).linear[:2])  # as sent: serialized
                command[0, i] = alone[i].act(own_row(obs, i))
                np.testing.assert_allclose(mine, command[0, i], rtol=0, atol=1e-9)
            world.step(command)
        # uav2's own odometry of the next stamp never comes: uav0, ready, waits for it (uav1
        # waits for uav2 as a peer) until uav0's own next odometry runs the batch
        for j in (0, 1, 3):
            hub.on_odom(j, odometry(j))
        assert len(sent[0]) == 3 and 0 in batch.entries
        world.step(np.zeros((1, agents, 2)))
        hub.on_odom(0, odometry(0))
        assert len(sent[0]) == 4 and 0 not in batch.entries and len(sent[1]) == 3
    finally:
        rclpy.try_shutdown(context=context)
        domain.close()


def test_container_parses_the_outcomes_table_once_for_every_hosted_node(monkeypatch):
    """One /world/outcomes subscription per container, parsed once: every hosted node learns
    from it who departed and its own outcome."""
    domain = Domain()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain.id, args=["--ros-args", "-p", "variant:=orca"])
    try:
        host = Node("policy_container", context=context)
        hub = InputHub(host, ScanBackoff(10.0, 10.0))
        nodes = [PolicyNode(namespace=f"/uav{i}", input_hub=hub, context=context) for i in range(3)]
        for node in nodes:
            node.now_s = lambda: 5.0
            for k in range(4):
                node.core.view.add_known(k)
        subscribed = [sub.topic_name for node in nodes for sub in node.subscriptions]
        assert topics.OUTCOMES not in subscribed
        rows = [OutcomeRow(j, outcome, 4.0 if outcome is not Outcome.FLYING else float("nan"), 20.0)
                for j, outcome in enumerate([Outcome.FLYING, Outcome.SUCCESS, Outcome.FLYING, Outcome.COLLISION])]
        parsed = []
        real = incoming.outcomes_from_msg
        monkeypatch.setattr(incoming, "outcomes_from_msg", lambda msg: parsed.append(1) or real(msg))
        hub.on_outcomes(outgoing.outcomes_msg(5.0, rows))
        assert len(parsed) == 1
        assert [node.core.own_outcome for node in nodes] == [Outcome.FLYING, Outcome.SUCCESS, Outcome.FLYING]
        for node in nodes:
            assert node.core.view.departed >= {1, 3} - {node.core.own_id}
    finally:
        rclpy.try_shutdown(context=context)
        domain.close()


def test_bench_container_times_every_part_of_a_control_step():
    domain = Domain()
    try:
        out = subprocess.run([sys.executable, str(ROOT / "scripts" / "bench_container.py"), "--uavs", "4",
                              "--hosted", "2", "--steps", "2"], capture_output=True, text=True,
                             timeout=120, env=domain.env)
    finally:
        domain.close()
    assert out.returncode == 0, out.stderr[-2000:]
    assert "rltcw-sp, 2 hosted of 4 UAVs: step" in out.stdout
    for part in ("read odometry", "one observation build", "batched decisions", "publish commands"):
        assert part in out.stdout
