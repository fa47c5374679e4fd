"""``mavlink_vehicle_emulator``: an emulated PX4 or ArduPilot multicopter on a MAVLink link.

No ROS: pymavlink over UDP (or any pymavlink URL). It sends HEARTBEAT at 1 Hz, LOCAL_POSITION_NED
and ATTITUDE at ``--rate-hz``, answers COMMAND_LONG with COMMAND_ACK and follows velocity
set-points (see ``emulator.py``). The default URL mirrors PX4 SITL's offboard link (it sends to
UDP 14540, where the bridge listens with ``udpin:0.0.0.0:14540``). The test peer of the bridge,
and a dry run before real hardware. Stops on SIGINT / SIGTERM (exit 0) or after ``--duration``.
"""

from __future__ import annotations

import argparse
import math
import select
import signal
import sys
import time

from pymavlink.dialects.v20 import common as mavlink

from uav_mavlink_bridge import modes, ned
from uav_mavlink_bridge.emulator import EmulatorConfig, Vehicle
from uav_mavlink_bridge.link import LinkError, drain, open_link

PROG = "mavlink_vehicle_emulator"
STATUS_PERIOD_S = 5.0


def _triple(text: str) -> tuple[float, float, float]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3 or not all(map(math.isfinite, values)):
        raise argparse.ArgumentTypeError(f"expected X,Y,Z (three finite numbers), got {text!r}")
    return values  # type: ignore[return-value]


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0].replace("``", ""))
    p.add_argument("--url", default="udpout:127.0.0.1:14540",
                   help="pymavlink connection URL (default udpout:127.0.0.1:14540, as PX4 SITL)")
    p.add_argument("--system-id", type=int, default=1, choices=range(1, 256), metavar="1..255",
                   help="MAVLink system id (default 1)")
    p.add_argument("--autopilot", choices=modes.AUTOPILOTS, default=modes.PX4)
    p.add_argument("--rate-hz", type=_positive, default=30.0,
                   help="LOCAL_POSITION_NED and ATTITUDE rate (default 30)")
    p.add_argument("--tau", type=_positive, default=0.3, help="velocity time constant, s (default 0.3)")
    p.add_argument("--setpoint-timeout", type=_positive, default=1.0,
                   help="s without set-points before holding (default 1.0, PX4 COM_OF_LOSS_T)")
    p.add_argument("--origin", type=_triple, default=(0.0, 0.0, 0.0), metavar="X,Y,Z",
                   help="where the vehicle boots, map ENU m: its local origin (the MAVLink stream "
                        "is local; this only labels the log in map coordinates)")
    p.add_argument("--airborne", type=float, default=0.0, metavar="HEIGHT",
                   help="boot armed and hovering HEIGHT m above the origin (PX4 AUTO.LOITER, Copter GUIDED); "
                        "0 (default): on the ground, disarmed")
    p.add_argument("--heading", type=float, default=0.0, metavar="RAD",
                   help="boot heading, map ENU yaw in rad (0: facing east; default 0)")
    p.add_argument("--duration", type=float, default=0.0, help="stop after this many s (0: run until signalled)")
    return p


def _map_position(vehicle: Vehicle, origin) -> tuple[float, float, float]:
    x, y, z = ned.ned_to_enu(*vehicle.position)
    return (origin[0] + x, origin[1] + y, origin[2] + z)


def _next(due: float, period: float, now: float) -> float:
    """The next due time of a periodic send: on the grid, or a period from now if it fell behind."""
    due += period
    return due if due > now else now + period


class Emulator:
    """The socket loop around a ``Vehicle``."""

    def __init__(self, args: argparse.Namespace, conn):
        self.args, self.conn = args, conn
        self.vehicle = Vehicle(EmulatorConfig(args.autopilot, args.tau, args.setpoint_timeout))
        if args.airborne > 0:
            self.vehicle.start_airborne(args.airborne)
        self.vehicle.yaw = ned.yaw_enu_to_ned(args.heading)
        self.t0 = time.monotonic()
        self.ignored: dict[str, float] = {}
        self.setpoints_heard = 0   # since the last status line
        self.status_since = self.t0

    def boot_ms(self, now: float) -> int:
        return int((now - self.t0) * 1000.0) & 0xFFFFFFFF

    def log(self, text: str) -> None:
        print(f"[{PROG} {self.args.system_id}] {text}", flush=True)

    def handle(self, now: float, msg) -> None:
        kind = msg.get_type()
        if kind == "COMMAND_LONG" and msg.target_system in (0, self.args.system_id):
            params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
            result = self.vehicle.command_long(now, msg.command, params)
            self.conn.mav.command_ack_send(msg.command, result, 0, 0, msg.get_srcSystem(),
                                           msg.get_srcComponent())
        elif kind == "SET_MODE" and msg.target_system == self.args.system_id:
            self.vehicle.set_mode(now, msg.base_mode, msg.custom_mode)
        elif kind == "SET_POSITION_TARGET_LOCAL_NED" and msg.target_system == self.args.system_id:
            self.setpoints_heard += 1
            why = self.vehicle.setpoint(now, msg.coordinate_frame, msg.type_mask, (msg.vx, msg.vy, msg.vz), msg.yaw)
            if why is not None and now - self.ignored.get(why, -math.inf) > STATUS_PERIOD_S:
                self.ignored[why] = now
                self.log(f"set-point ignored: {why}")

    def send_telemetry(self, now: float) -> None:
        v, ms = self.vehicle, self.boot_ms(now)
        self.conn.mav.local_position_ned_send(ms, *v.position, *v.velocity)
        self.conn.mav.attitude_send(ms, v.roll, v.pitch, v.yaw, *v.rates)

    def send_heartbeat(self) -> None:
        hb = self.vehicle.heartbeat()
        self.conn.mav.heartbeat_send(mavlink.MAV_TYPE_QUADROTOR, modes.MAV_AUTOPILOT[self.args.autopilot],
                                     hb["base_mode"], hb["custom_mode"], hb["system_status"])

    def status(self) -> str:
        """One line: mode, arming, map and local position, speed, set-point rate since the last."""
        now = time.monotonic()
        v, rate = self.vehicle, self.setpoints_heard / max(now - self.status_since, 1e-3)
        self.setpoints_heard, self.status_since = 0, now
        x, y, z = _map_position(v, self.args.origin)
        return (f"{modes.mode_name(self.args.autopilot, v.custom_mode)} {'armed' if v.armed else 'disarmed'}, "
                f"map ({x:.2f}, {y:.2f}, {z:.2f}) m, local NED ({v.position[0]:.2f}, {v.position[1]:.2f}, "
                f"{v.position[2]:.2f}), speed {math.hypot(v.velocity[0], v.velocity[1]):.2f} m/s, "
                f"set-points {rate:.1f} Hz")

    def run(self, stop) -> None:
        period = 1.0 / self.args.rate_hz
        last = next_telemetry = next_heartbeat = time.monotonic()
        next_status = last + STATUS_PERIOD_S
        end = last + self.args.duration if self.args.duration > 0 else math.inf
        while not stop() and time.monotonic() < end:
            now = time.monotonic()
            for msg in drain(self.conn):
                self.handle(now, msg)
            self.vehicle.step(now, now - last)
            last = now
            for text in self.vehicle.events:
                self.log(text)
            self.vehicle.events.clear()
            if now >= next_heartbeat:
                self.send_heartbeat()
                next_heartbeat = _next(next_heartbeat, 1.0, now)
            if now >= next_telemetry:
                self.send_telemetry(now)
                next_telemetry = _next(next_telemetry, period, now)
            if now >= next_status:
                self.log(self.status())
                next_status += STATUS_PERIOD_S
            wait = min(next_telemetry, next_heartbeat) - time.monotonic()
            if wait > 0:
                select.select([self.conn.fd], [], [], min(wait, 0.05))


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not math.isfinite(args.heading):
        parser.error(f"--heading: expected a finite yaw in rad, got {args.heading!r}")
    if not (math.isfinite(args.airborne) and args.airborne >= 0):
        parser.error(f"--airborne: expected a height >= 0, got {args.airborne!r}")
    try:
        conn = open_link(args.url, args.system_id, mavlink.MAV_COMP_ID_AUTOPILOT1)
    except LinkError as exc:
        print(f"{PROG}: error: --url: {exc}", file=sys.stderr)
        return 2
    stopping = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stopping.append(True))
    emulator = Emulator(args, conn)
    emulator.log(f"{args.autopilot} multicopter on {args.url}, telemetry {args.rate_hz:g} Hz, "
                 f"tau {args.tau:g} s, booted at map {args.origin}")
    emulator.run(lambda: bool(stopping))
    emulator.log(f"stopping: {emulator.status()}")
    conn.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
