"""MAVLink connections (pymavlink, no rclpy): connection URLs checked before use, and the few
messages the bridge and the emulator send.

URLs (pymavlink's forms, plus the ``scheme://`` spelling MAVSDK and PX4's docs use):
``udpin:HOST:PORT`` (listen; PX4 SITL sends its offboard link to 14540), ``udpout:HOST:PORT``
(send first), ``udp:HOST:PORT`` (= udpin), ``tcp:HOST:PORT`` (ArduPilot SITL: 5760),
``tcpin:HOST:PORT``, and serial ``/dev/ttyACM0:57600``, ``/dev/ttyUSB0,921600``,
``serial:/dev/ttyAMA0:921600`` or ``COM3:57600`` (baud 57600 if omitted).
MAVLink 2 is used (``MAVLINK20=1`` unless the environment says otherwise).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from uav_mavlink_bridge import modes
from uav_mavlink_bridge.setpoints import VelocitySetpoint

NET_SCHEMES = ("udpin", "udpout", "udp", "tcp", "tcpin")
DEFAULT_BAUD = 57600
BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 921600, 1500000, 2000000, 3000000)
_NET = re.compile(r"^(udpin|udpout|udp|tcp|tcpin):(?://)?([^:/]*):([0-9]{1,5})$")
_SERIAL = re.compile(r"^(?:serial:(?://)?)?(/dev/[^:,]+|COM[0-9]+)(?:[:,]([0-9]+))?$", re.IGNORECASE)


class LinkError(ValueError):
    """A connection URL that cannot be used; the message says why in one line."""


@dataclass(frozen=True)
class LinkAddress:
    """What pymavlink's ``mavlink_connection`` needs: its device string and, for serial, the baud."""

    device: str
    baud: int | None = None

    @property
    def serial(self) -> bool:
        return self.baud is not None


def parse_url(url: str) -> LinkAddress:
    """The pymavlink device of a connection URL; raises LinkError for anything else."""
    text = (url or "").strip()
    net = _NET.match(text)
    if net:
        scheme, host, port = net.group(1), net.group(2), int(net.group(3))
        if not 1 <= port <= 65535:
            raise LinkError(f"connection URL {url!r}: port {port} out of range 1..65535")
        if not host:
            if scheme not in ("udpin", "udp", "tcpin"):
                raise LinkError(f"connection URL {url!r}: {scheme} needs a host")
            host = "0.0.0.0"
        return LinkAddress(f"{'udpin' if scheme == 'udp' else scheme}:{host}:{port}")
    serial = _SERIAL.match(text)
    if serial:
        baud = int(serial.group(2)) if serial.group(2) else DEFAULT_BAUD
        if baud not in BAUDS:
            raise LinkError(f"connection URL {url!r}: unusual baud {baud} (one of {', '.join(map(str, BAUDS))})")
        return LinkAddress(serial.group(1), baud)
    raise LinkError(f"connection URL {url!r} not understood: expected udpin:HOST:PORT, "
                    f"udpout:HOST:PORT, tcp:HOST:PORT or a serial device such as /dev/ttyACM0:57600")


def open_link(url: str, source_system: int, source_component: int):
    """A pymavlink connection for ``url``; raises LinkError (one line) if it cannot be opened."""
    address = parse_url(url)
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavutil

    try:
        if address.serial:
            return mavutil.mavlink_connection(address.device, baud=address.baud, dialect="common",
                                              source_system=source_system,
                                              source_component=source_component, autoreconnect=True)
        return mavutil.mavlink_connection(address.device, dialect="common", source_system=source_system,
                                          source_component=source_component)
    except (OSError, ValueError) as exc:
        raise LinkError(f"cannot open {url!r}: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - pyserial raises its own SerialException
        raise LinkError(f"cannot open {url!r}: {type(exc).__name__}: {exc}") from None


def drain(conn, limit: int = 1000) -> list:
    """Every MAVLink message waiting on ``conn`` (non-blocking), at most ``limit``."""
    out = []
    while len(out) < limit:
        msg = conn.recv_match(blocking=False)
        if msg is None:
            break
        if msg.get_type() != "BAD_DATA":
            out.append(msg)
    return out


# --- what the bridge sends -----------------------------------------------------------------------

AUTOPILOT_COMPONENT = mavlink.MAV_COMP_ID_AUTOPILOT1
BRIDGE_COMPONENT = mavlink.MAV_COMP_ID_ONBOARD_COMPUTER


def send_heartbeat(conn) -> None:
    """The bridge's own 1 Hz HEARTBEAT: an onboard controller, not an autopilot."""
    conn.mav.heartbeat_send(mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                            mavlink.MAV_STATE_ACTIVE)


def send_setpoint(conn, target_system: int, time_boot_ms: int, sp: VelocitySetpoint) -> None:
    """One SET_POSITION_TARGET_LOCAL_NED."""
    conn.mav.set_position_target_local_ned_send(time_boot_ms & 0xFFFFFFFF, target_system,
                                                AUTOPILOT_COMPONENT, **sp.fields())


def send_mode(conn, target_system: int, autopilot: str, custom_mode: int) -> None:
    """MAV_CMD_DO_SET_MODE: param2/param3 are PX4's main/sub mode, or Copter's mode number."""
    main, sub = modes.px4_main_sub(custom_mode) if autopilot == modes.PX4 else (custom_mode, 0)
    conn.mav.command_long_send(target_system, AUTOPILOT_COMPONENT, mavlink.MAV_CMD_DO_SET_MODE, 0,
                               mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, main, sub, 0, 0, 0, 0)


def send_arm(conn, target_system: int) -> None:
    conn.mav.command_long_send(target_system, AUTOPILOT_COMPONENT, mavlink.MAV_CMD_COMPONENT_ARM_DISARM,
                               0, 1, 0, 0, 0, 0, 0, 0)


def send_takeoff(conn, target_system: int, height_m: float) -> None:
    """MAV_CMD_NAV_TAKEOFF to ``height_m`` (param7; Copter reads it above home; yaw kept)."""
    conn.mav.command_long_send(target_system, AUTOPILOT_COMPONENT, mavlink.MAV_CMD_NAV_TAKEOFF, 0,
                               0, 0, 0, float("nan"), 0, 0, height_m)


def result_name(result: int) -> str:
    """MAV_RESULT's name (``MAV_RESULT_DENIED``) for the log."""
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name if entry is not None else f"MAV_RESULT {result}"
