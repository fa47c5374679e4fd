"""End to end: the MAVLink vehicle emulator process, the mavlink_bridge node process and a
test-side rclpy node on real DDS. The bridge arms, takes off and enters OFFBOARD / GUIDED; a
cmd_vel in map moves the emulated vehicle in that ENU direction and the bridge's odometry
(posed in uav0/odom, origin latched on /uav0/odom_origin) shows it in map = origin + local.
Also: the clamp, a NaN command ignored, the stale-command hold, the lost link, bad parameters."""

import math
import re
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("pymavlink")

from geometry_msgs.msg import TransformStamped, TwistStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from mavlink_support import free_udp_port, start_emulator  # noqa: E402
from ros_support import Domain, stop  # noqa: E402
from uav_msgs_py import incoming, outgoing, qos  # noqa: E402

ORIGIN = (100.0, 50.0, 0.0)
TAKEOFF_M = 8.0


class Listener:
    """The test's node: odometry and origin of uav0, a cmd_vel publisher."""

    def __init__(self, domain_id: int):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("bridge_test", context=self.context)
        self.odom: list[tuple[float, Odometry]] = []
        self.origins: dict[str, tuple[float, float, float]] = {}
        self.node.create_subscription(Odometry, "/uav0/odom",
                                      lambda m: self.odom.append((time.monotonic(), m)), qos.SENSOR_SUB)
        self.node.create_subscription(TransformStamped, "/uav0/odom_origin", self.on_origin, qos.LATCHED)
        self.cmd = self.node.create_publisher(TwistStamped, "/uav0/cmd_vel", qos.COMMAND)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def on_origin(self, msg):
        frame, origin = incoming.odom_origin_from_msg(msg)
        self.origins[frame] = origin

    def state(self, msg: Odometry):
        return incoming.odometry_to_state(msg, "uav0", self.origins)

    def latest(self):
        return self.state(self.odom[-1][1])

    def spin(self, seconds: float, velocity=None, frame="map") -> None:
        """Spin for ``seconds``, publishing ``velocity`` at 10 Hz if given (stamped now)."""
        end, next_cmd = time.monotonic() + seconds, time.monotonic()
        while time.monotonic() < end:
            if velocity is not None and time.monotonic() >= next_cmd:
                now = self.node.get_clock().now().nanoseconds * 1e-9
                self.cmd.publish(outgoing.to_msg(outgoing.command(now, velocity, frame)))
                next_cmd += 0.1
            self.executor.spin_once(timeout_sec=0.02)

    def wait(self, predicate, timeout_s: float, velocity=None) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if predicate():
                return True
            self.spin(0.1, velocity)
        return predicate()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _bridge_args(port: int, autopilot: str) -> list[str]:
    return ["-r", "__ns:=/uav0", "-p", f"connection_url:=udpin:127.0.0.1:{port}", "-p", "target_system:=2",
            "-p", f"autopilot:={autopilot}", "-p", f"origin:=[{ORIGIN[0]}, {ORIGIN[1]}, {ORIGIN[2]}]",
            "-p", "arm_and_takeoff:=true", "-p", f"takeoff_altitude:={TAKEOFF_M}", "-p", "climb_rate:=4.0",
            "-p", "odom_period:=0.1", "-p", "cmd_timeout:=0.6", "-p", "link_timeout:=1.5",
            "-p", "cmd_vel_commander:=/bridge_test"]  # the test's node commands the UAV


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_bridge_flies_the_emulated_vehicle_where_cmd_vel_says(tmp_path, autopilot):
    domain = Domain()
    port = free_udp_port()
    bridge_log, emulator_log = tmp_path / "bridge.log", tmp_path / "emulator.log"
    bridge = domain.node("uav_mavlink_bridge", "mavlink_bridge", _bridge_args(port, autopilot), bridge_log)
    emulator = start_emulator(["--url", f"udpout:127.0.0.1:{port}", "--system-id", "2", "--autopilot", autopilot,
                               "--rate-hz", "30", "--origin", "100,50,0"], emulator_log)
    listener = Listener(domain.id)
    try:
        def logs():
            return f"--- bridge\n{bridge_log.read_text()[-3000:]}\n--- emulator\n{emulator_log.read_text()[-2000:]}"

        assert listener.wait(lambda: listener.origins.get("uav0/odom") == ORIGIN, 30.0), logs()
        assert listener.wait(lambda: listener.odom and listener.latest().altitude >= TAKEOFF_M - 1.0, 30.0), logs()
        msg = listener.odom[-1][1]
        assert msg.header.frame_id == "uav0/odom" and msg.child_frame_id == "uav0/base_link"
        start = listener.latest()
        np.testing.assert_allclose(start.position, ORIGIN[:2], atol=0.05)   # map = origin + local (0, 0)
        assert "arm and take-off: done" in bridge_log.read_text() or listener.wait(
            lambda: "arm and take-off: done" in bridge_log.read_text(), 5.0), logs()

        # 3 m/s north in map for 3 s: the vehicle flies north, the odometry says so.
        t0 = time.monotonic()
        listener.spin(3.0, velocity=(0.0, 3.0))
        moved = listener.latest()
        dy = moved.position[1] - start.position[1]
        print(f"{autopilot}: {dy:.2f} m north in 3 s at 3 m/s (lag {3.0 - dy / 3.0:.2f} s)")
        assert 6.0 < dy < 9.5, logs()
        assert abs(moved.position[0] - start.position[0]) < 0.3
        np.testing.assert_allclose(moved.velocity, [0.0, 3.0], atol=0.25)
        assert moved.yaw == pytest.approx(math.pi / 2, abs=0.1)          # facing north (yaw follows)
        assert moved.altitude == pytest.approx(TAKEOFF_M, abs=0.5)
        # lag: time from the first command to half the commanded speed in the odometry
        half = next(t for t, m in listener.odom if t >= t0 and listener.state(m).velocity[1] >= 1.5)
        print(f"{autopilot}: cmd_vel -> odometry at half speed after {half - t0:.3f} s")

        # Odometry is stamped on the odom_period grid (0.1 s) of the node clock, one message a step.
        stamps = [incoming.from_stamp(m.header.stamp) for _, m in listener.odom[-20:]]
        steps = [round(t / 0.1) for t in stamps]
        assert all(abs(t - 0.1 * k) < 1e-6 for t, k in zip(stamps, steps)), stamps
        assert all(b > a for a, b in zip(steps, steps[1:])), steps

        # A body-frame command: 2 m/s forward = north now.
        listener.spin(1.5, velocity=(2.0, 0.0), frame="uav0/base_link")
        np.testing.assert_allclose(listener.latest().velocity, [0.0, 2.0], atol=0.3)

        # 20 m/s east is clamped to v_max (10); NaN commands are ignored (and logged).
        listener.spin(3.0, velocity=(20.0, 0.0))
        fast = listener.latest()
        assert 9.0 < fast.velocity[0] <= 10.2 and abs(fast.velocity[1]) < 0.6, fast.velocity
        listener.spin(0.3, velocity=(math.nan, 0.0))
        # Commands stop: after cmd_timeout the vehicle holds.
        listener.spin(2.5)
        held = listener.latest()
        assert math.hypot(*held.velocity) < 0.2, held.velocity
        text = bridge_log.read_text()
        assert re.search(r"cmd_vel ignored: cmd_vel: .*\(nan, 0\.0\)", text), logs()
        for needle in ("clamped to v_max 10 m/s", "hold: last cmd_vel", "passed (HEARTBEAT"):
            assert needle in text, (needle, logs())

        # The link goes: odometry stops within link_timeout (1.5 s) and the bridge says so.
        assert stop(emulator) == 0
        rates = [float(r) for r in re.findall(r"set-points ([0-9.]+) Hz", emulator_log.read_text())]
        print(f"{autopilot}: set-point rate seen by the emulator: {rates} Hz")
        assert rates and max(rates) >= 18.0, emulator_log.read_text()
        gone = time.monotonic()
        listener.spin(3.0)
        last = listener.odom[-1][0]
        assert last - gone < 2.0, last - gone
        assert listener.wait(lambda: "link lost" in bridge_log.read_text(), 3.0), logs()
    finally:
        listener.close()
        stop(emulator)
        code = stop(bridge)
        domain.close()
    assert code == 0, bridge_log.read_text()[-2000:]
    assert "Traceback" not in bridge_log.read_text()


def test_a_stopping_bridge_leaves_the_vehicle_holding(tmp_path):
    """SIGINT the bridge mid-flight: its last set-point is a hold, so the vehicle stops at once
    (the emulator's own set-point-loss failsafe is set to 30 s here, far beyond the check)."""
    domain = Domain()
    port = free_udp_port()
    bridge_log, emulator_log = tmp_path / "bridge.log", tmp_path / "emulator.log"
    args = _bridge_args(port, "px4") + ["-p", "cmd_timeout:=5.0"]
    bridge = domain.node("uav_mavlink_bridge", "mavlink_bridge", args, bridge_log)
    emulator = start_emulator(["--url", f"udpout:127.0.0.1:{port}", "--system-id", "2", "--autopilot", "px4",
                               "--rate-hz", "30", "--origin", "100,50,0", "--setpoint-timeout", "30"],
                              emulator_log)
    listener = Listener(domain.id)
    try:
        assert listener.wait(lambda: "arm and take-off: done" in bridge_log.read_text(), 40.0), \
            bridge_log.read_text()[-3000:]
        listener.spin(2.0, velocity=(3.0, 0.0))
        assert listener.latest().velocity[0] > 2.0
        assert stop(bridge) == 0, bridge_log.read_text()[-2000:]
        time.sleep(1.5)
    finally:
        listener.close()
        stop(bridge)
        stop(emulator)
        domain.close()
    assert "hold set-point sent" in bridge_log.read_text(), bridge_log.read_text()[-2000:]
    final = re.search(r"stopping: .* speed ([0-9.]+) m/s", emulator_log.read_text())
    assert final and float(final.group(1)) < 0.3, emulator_log.read_text()[-1500:]


@pytest.mark.parametrize("args,needle", [
    (["-r", "__ns:=/uav0", "-p", "connection_url:=bogus://x"], "parameter connection_url: connection URL 'bogus://x' not understood"),
    (["-r", "__ns:=/uav0", "-p", "autopilot:=betaflight"], "parameter autopilot: 'betaflight' unknown"),
    (["-r", "__ns:=/robot", "-p", "connection_url:=udpin:127.0.0.1:0"], "is not a UAV's"),
    (["-r", "__ns:=/uav1", "-p", "origin:=[1.0, 2.0]"], "parameter origin: [1.0, 2.0] must be three finite numbers"),
])
def test_bad_parameters_stop_the_bridge_with_one_line(tmp_path, args, needle):
    domain = Domain()
    try:
        log = tmp_path / "bridge.log"
        proc = domain.node("uav_mavlink_bridge", "mavlink_bridge", args, log)
        assert proc.wait(60) == 2
        text = log.read_text()
        assert needle in text.strip().splitlines()[-1] and "Traceback" not in text, text
    finally:
        domain.close()
