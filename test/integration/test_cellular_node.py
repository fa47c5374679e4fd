"""The cellular node measures the UAVs of one odometry stamp together (at the first stamp, every
UAV it found), each exactly as ``RadioModel.measure_uav`` measures it alone, and never waits
longer than ``batch_timeout`` for a UAV that stopped reporting (in process: odometry fed to the
raw-subscription callback, the SINR messages captured as the bytes sent)."""

from __future__ import annotations

import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from ros_support import Domain  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from uav_cellular_model.cellular_node import CellularNode  # noqa: E402
from uav_cellular_model.radio import RadioModel, to_db  # noqa: E402
from uav_msgs_py import incoming, outgoing, topics  # noqa: E402
from uav_msgs_py.scenario import load_scenario  # noqa: E402

SEED = 2_000_123
UAVS = 3


class Sent(list):
    """Stands in for a publisher: keeps what is published."""

    def publish(self, data: bytes) -> None:
        self.append(data)


def test_a_stamps_uavs_are_measured_together_as_each_alone():
    scenario = load_scenario("paper")
    radio = RadioModel(scenario)
    domain, context = Domain(), rclpy.Context()
    rclpy.init(context=context, domain_id=domain.id,
               args=["--ros-args", "-p", "use_sim_time:=true", "-p", f"seed:={SEED}",
                     "-p", "batch_timeout:=0.05"])
    try:
        node = CellularNode(context=context)  # sim time without /clock: now is 0
        sent = {j: Sent() for j in range(UAVS)}
        node.sinr_pub.update(sent)
        rng = np.random.default_rng(0)

        def report(j: int, stamp: float, position) -> None:
            node.on_odom(j, outgoing.to_bytes(outgoing.odometry(topics.uav_ns(j), stamp, position,
                                                       scenario.uav.altitude_m, 0.0, np.zeros(2))))

        def expect(j: int, stamp: float, position) -> None:
            step = int(round(stamp / scenario.timing.step_s))
            sinr, _ = radio.measure_uav(np.asarray(position), SEED, step, j)
            assert incoming.sinr_from_msg(sent[j][-1]).sinr_db == float(to_db(sinr))

        positions = rng.uniform(100, 600, (3, UAVS, 2))
        for j in range(UAVS):  # the first stamp: nobody heard before, every UAV found waited for
            assert all(len(sent[k]) == 0 for k in range(UAVS))
            report(j, 0.0, positions[0, j])
        for j in range(UAVS):
            assert len(sent[j]) == 1
            expect(j, 0.0, positions[0, j])
        for j in range(UAVS):  # the next: measured when the last of the three reports it
            assert all(len(sent[k]) == 1 for k in range(UAVS))
            report(j, 0.5, positions[1, j])
        for j in range(UAVS):
            assert len(sent[j]) == 2
            expect(j, 0.5, positions[1, j])
        report(0, 0.5, positions[1, 0])  # a re-sent stamp: the same message again
        assert sent[0][-1] == sent[0][-2]
        report(0, 1.0, positions[2, 0])  # uav2 stops reporting: measured after batch_timeout
        report(1, 1.0, positions[2, 1])
        assert len(sent[0]) == 3 and len(sent[1]) == 2
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + 2.0
        while len(sent[1]) < 3 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        assert len(sent[0]) == 4 and len(sent[1]) == 3 and len(sent[2]) == 2
        for j in (0, 1):
            expect(j, 1.0, positions[2, j])
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        domain.close()
