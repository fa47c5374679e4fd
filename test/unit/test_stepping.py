"""The simulator node's stepping core (no ROS): the start-up wait for the fleet, the lockstep
step / overdue / re-send rule, and the command latency the run record carries."""

from __future__ import annotations

import pytest

from uav_sim_world.stepping import CommandLatency, Lockstep, Startup, Stepper


def stepper() -> Stepper:
    return Stepper(startup_settle_s=1.0, startup_timeout_s=60.0, lockstep_timeout_s=5.0,
                   resend_period_s=0.2, waiting_since=0.0)


def test_the_flight_starts_once_the_fleet_has_been_ready_for_the_settle_time_or_at_the_timeout():
    s = stepper()
    assert s.before_start(0.5, fleet_ready=False) is Startup.WAIT
    assert s.before_start(1.0, fleet_ready=True) is Startup.WAIT
    assert s.before_start(1.9, fleet_ready=False) is Startup.WAIT     # a node left: settle again
    assert s.before_start(2.0, fleet_ready=True) is Startup.WAIT
    assert s.before_start(3.0, fleet_ready=True) is Startup.READY
    late = stepper()
    assert late.before_start(60.5, fleet_ready=False) is Startup.TIMED_OUT


def test_lockstep_steps_when_all_answered_resends_while_waiting_and_steps_when_overdue():
    s = stepper()
    s.step_sent = s.last_send = 10.0
    assert s.lockstep(10.1, missing=False) is Lockstep.STEP
    assert s.lockstep(10.1, missing=True) is Lockstep.WAIT
    assert s.lockstep(10.25, missing=True) is Lockstep.RESEND
    s.last_send = 10.25
    assert s.lockstep(10.3, missing=True) is Lockstep.WAIT
    assert s.lockstep(15.5, missing=True) is Lockstep.OVERDUE


def test_command_latency_counts_the_first_answer_per_step_and_says_when_the_fleet_is_idle():
    latency = CommandLatency(uavs=3, period_s=0.1)
    latency.sent(step=0, wall_s=1.0, active=[0, 1, 2])
    assert not latency.answered(0, 0, 1.05, current_step=0)
    assert not latency.answered(0, 0, 1.06, current_step=0)          # a repeat: not counted
    assert not latency.answered(1, 0, 1.2, current_step=0)           # late: counted, not on time
    assert latency.answered(2, 0, 1.08, current_step=0)              # the last one: idle
    assert not latency.answered(2, 7, 1.1, current_step=0)           # a step never sent
    record = latency.as_record()
    assert record["cycles"] == [1, 1, 1] and record["on_time_cycles"] == [1, 0, 1]
    assert record["latency_s"][1] == [pytest.approx(0.2)]
    latency.sent(step=1, wall_s=2.0, active=[0])
    latency.new_case()
    assert not latency.answered(0, 1, 2.05, current_step=1)          # the last case's step
