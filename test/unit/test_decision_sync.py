"""The policy node's pure cores (no ROS): the decision sync (when a pending decision is ready,
what a new own stamp means, the deadline armed and disarmed, the answer re-sent for a repeated
stamp), the odometry watchdog, the start-up log and the SINR fallback."""

from __future__ import annotations

import pytest

from uav_nav_policy.node.decision_sync import DecisionSync, Next, OwnStamp
from uav_nav_policy.node.sinr_fallback import SinrFallback
from uav_nav_policy.node.start_up import StartUpLog
from uav_nav_policy.node.watchdog import OdometryWatchdog


class Deadline:
    """The node's deadline timer, as the core sees it."""

    def __init__(self):
        self.running = False
        self.arms = 0

    def arm(self):
        if not self.running:
            self.running, self.arms = True, self.arms + 1

    def disarm(self):
        self.running = False


@pytest.fixture
def sync_and_deadline():
    fleet = {"counted": {1, 2, "sinr"}}
    deadline = Deadline()
    sync = DecisionSync(lambda _stamp: set(fleet["counted"]), deadline.arm, deadline.disarm)
    return sync, deadline, fleet


def test_a_decision_waits_for_every_peer_and_the_sinr_of_its_stamp(sync_and_deadline):
    sync, deadline, _ = sync_and_deadline
    assert sync.next(has_goal=True) is Next.NOTHING
    assert sync.classify(1.0, now_s=1.0, max_age_s=2.0) is OwnStamp.NEW
    sync.begin(1.0, wall_s=10.0)
    assert sync.next(has_goal=False) is Next.GOAL and not deadline.running
    assert sync.next(has_goal=True) is Next.WAIT and deadline.running
    assert not sync.heard(1, 0.5)              # an older report does not count
    assert sync.heard(1, 1.0) and sync.heard("sinr", 1.2)
    assert not sync.heard(1, 1.0)              # heard already
    assert sync.next(has_goal=True) is Next.WAIT and deadline.arms == 1   # armed once
    assert sync.heard(2, 1.0) and sync.next(has_goal=True) is Next.DECIDE
    assert sync.take() == (1.0, 10.0)
    assert not deadline.running and sync.next(has_goal=True) is Next.NOTHING
    with pytest.raises(RuntimeError):
        sync.take()


def test_own_stamps_repeat_go_stale_or_restart_the_clock(sync_and_deadline):
    sync, _, _ = sync_and_deadline
    sync.begin(5.0, 0.0)
    assert sync.classify(5.0, 5.0, 2.0) is OwnStamp.STALE     # the pending one again
    assert sync.classify(5.5, 5.5, 2.0) is OwnStamp.NEW
    stamp, _ = sync.take()
    sync.answered(stamp, b"cmd")
    assert sync.classify(5.0, 5.0, 2.0) is OwnStamp.REPEAT and sync.last == (5.0, b"cmd")
    assert sync.classify(4.5, 5.0, 2.0) is OwnStamp.STALE      # reordered
    assert sync.classify(0.1, 0.1, 2.0) is OwnStamp.CLOCK_BACK  # the clock is far behind the answer
    assert not sync.owes(5.0) and sync.owes(5.5)
    sync.reset()
    assert sync.last is None and sync.owes(5.0) and sync.classify(0.1, 0.1, 2.0) is OwnStamp.NEW


def test_departed_peers_and_the_deadline_end_the_wait(sync_and_deadline):
    sync, deadline, fleet = sync_and_deadline
    assert not sync.refresh()
    sync.begin(2.0, 0.0)
    sync.next(has_goal=True)
    fleet["counted"] = {2, "sinr"}             # uav1 finished
    assert sync.refresh() and sync.waiting == {2, "sinr"}
    assert sync.heard("sinr", 2.0)
    assert sync.missing() == {2}               # what the deadline gives up on
    sync.drop()                                # e.g. the own UAV finished
    assert sync.missing() == set() and not deadline.running and sync.pending is None


def test_the_odometry_watchdog_fires_once_while_flying_and_clears_when_odometry_returns():
    dog = OdometryWatchdog(timeout_s=2.0)
    assert not dog.live and dog.check(100.0, flying=True) is None   # nothing heard yet
    assert dog.arrived(10.0) is None and dog.live
    assert dog.check(11.5, flying=True) is None
    assert dog.check(13.0, flying=False) is None                    # finished: no alarm
    assert dog.check(13.0, flying=True) == pytest.approx(3.0) and not dog.live
    assert dog.check(20.0, flying=True) is None                     # said once
    assert dog.arrived(21.0) == pytest.approx(11.0) and dog.live    # back after 11 s


def test_the_start_up_log_keeps_each_inputs_first_arrival_until_the_first_command():
    log = StartUpLog()
    log.note("node built", 0.8)
    log.note("goal", 1.2)
    log.note("node built", 5.0)                                     # only the first counts
    line = log.first_command("uav0", 1.4)
    assert line == "uav0: first decided command 1.40 s after the process started (first node built 0.80 s, goal 1.20 s)"
    log.note("clock", 2.0)
    assert log.first_command("uav0", 2.0) is None and "clock" not in log.first


def test_the_sinr_fallback_is_said_once_per_outage_and_not_while_the_first_measurement_comes():
    fallback = SinrFallback("/uav0/sinr", timeout_s=1.0)
    assert fallback.decided(0.0, measured=False, ever_measured=False) is None      # starting up
    assert fallback.decided(0.5, measured=False, ever_measured=False) is None
    level, line = fallback.decided(1.5, measured=False, ever_measured=False)
    assert level == "warning" and "for t = 1.50 s: falling back to the SINR prediction" in line
    assert fallback.decided(2.0, measured=False, ever_measured=False) is None      # said once
    assert fallback.decided(2.5, measured=True, ever_measured=True) == ("info", "SINR measurements on /uav0/sinr are back")
    assert fallback.decided(3.0, measured=True, ever_measured=True) is None
    assert fallback.decided(3.5, measured=False, ever_measured=True)[0] == "warning"  # a new outage
    fallback.reset()
    assert fallback.first_stamp is None and fallback.active
