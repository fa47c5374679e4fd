"""The command gate (uav_msgs_py.command_gate, no rclpy): only the plan's commander commands a UAV.

The ROS side (a stray publisher and an impostor during launched flights) is in test_ros_stack.
"""

from __future__ import annotations

from uav_msgs_py.command_gate import CommandGate, commander_present, resolve_commander

POLICY, STRAY, LATE = b"p" * 16, b"s" * 16, b"l" * 16


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def gate(graph: dict, clock: Clock, commander="/uav0/policy_node") -> CommandGate:
    return CommandGate(commander, lambda: dict(graph), clock=clock)


def test_names_resolve_in_the_uav_namespace():
    assert resolve_commander("policy_node", "uav3") == "/uav3/policy_node"
    assert resolve_commander("policy_node", "/uav3/") == "/uav3/policy_node"
    assert resolve_commander("/teleop", "uav3") == "/teleop"
    assert resolve_commander("policy_node", "") == "/policy_node"


def test_only_the_commander_passes_and_the_others_are_counted():
    clock = Clock()
    g = gate({POLICY: "/uav0/policy_node", STRAY: "/teleop"}, clock)
    seen = []
    g.on_refused = seen.append
    assert g.admit(POLICY, "a") == "a"
    assert g.admit(STRAY, "b") is None and g.admit(STRAY, "c") is None
    assert g.refused == {"/teleop": 2} and seen == ["/teleop", "/teleop"]
    assert g.admit(POLICY, "d") == "d" and not g.conflicts


def test_an_empty_commander_follows_any_publisher():
    g = gate({STRAY: "/teleop"}, Clock(), commander="")
    assert g.admit(STRAY, "x") == "x" and g.admit(b"?" * 16, "y") == "y"
    assert commander_present(["/teleop"], "") and not commander_present([], "")


def test_an_unnamed_publisher_is_held_until_the_graph_names_it():
    clock, graph = Clock(), {}
    g = gate(graph, clock)
    assert g.admit(LATE, "first") is None and g.admit(LATE, "newest") is None
    assert g.retry() == []                      # still unnamed, not yet timed out
    graph[LATE] = "/uav0/_NODE_NAME_UNKNOWN_"   # Fast DDS before the node's name is known
    clock.t = 0.2
    assert g.retry() == []
    graph[LATE] = "/uav0/policy_node"
    clock.t = 0.4
    assert g.retry() == ["newest"] and g.retry() == []
    assert g.admit(LATE, "next") == "next"


def test_an_unnamed_publisher_is_refused_after_the_timeout():
    clock = Clock()
    g = gate({}, clock)
    assert g.admit(STRAY, "x") is None
    clock.t = 1.5
    assert g.retry() == [] and g.refused == {"an unnamed publisher": 1}


def test_two_publishers_named_as_the_commander_are_a_conflict_and_the_uav_holds():
    clock = Clock()
    g = gate({POLICY: "/uav0/policy_node", LATE: "/uav0/policy_node"}, clock)
    assert g.admit(POLICY, "a") == "a"
    clock.t = 0.1
    assert g.admit(LATE, "b") is None and g.admit(POLICY, "c") is None
    assert len(g.conflicts) == 1 and "two publishers named /uav0/policy_node" in g.conflicts[0]
    clock.t = 2.0   # the impostor stopped: the one left commands again, no new conflict
    assert g.admit(POLICY, "d") == "d" and len(g.conflicts) == 1


def test_a_respawned_commander_is_no_conflict():
    """A killed node's publisher stays in the graph for a while but sends nothing."""
    clock = Clock()
    g = gate({POLICY: "/uav0/policy_node", LATE: "/uav0/policy_node"}, clock)
    assert g.admit(POLICY, "before") == "before"
    clock.t = 1.6   # the restarted node's first command, well after the killed one's last
    assert g.admit(LATE, "after") == "after" and not g.conflicts


def test_a_quick_restart_waits_for_its_predecessors_window_and_is_no_conflict():
    """A restart commanding within the window of the killed node's last command holds (refused,
    no conflict) until that window has passed; if the first one commands again, it is one."""
    clock = Clock()
    g = gate({POLICY: "/uav0/policy_node", LATE: "/uav0/policy_node"}, clock)
    assert g.admit(POLICY, "before") == "before"
    clock.t = 0.7
    assert g.admit(LATE, "early") is None and g.admit(LATE, "again") is None
    assert not g.conflicts and g.refused == {
        "/uav0/policy_node (a new one, while the one before commanded within 1 s)": 2}
    clock.t = 1.1
    assert g.admit(LATE, "after") == "after" and not g.conflicts
    clock.t = 1.2   # the first one was not dead after all: the two take turns
    assert g.admit(POLICY, "back") is None and len(g.conflicts) == 1


def test_presence_asks_the_graph():
    graph = {STRAY: "/teleop"}
    g = gate(graph, Clock())
    assert not g.present()
    graph[POLICY] = "/uav0/policy_node"
    assert g.present()
