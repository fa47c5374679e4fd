"""Declared, validated node parameters (ROS-dependent).

Every parameter is declared (so ``--ros-args -p name:=value`` and ``--params-file`` override it,
and ``ros2 param list`` shows it) with dynamic typing, then checked here: a value of the wrong
type or out of range is logged as an error and replaced by the default, so a malformed tuning
parameter never kills a node; a malformed ``fatal`` one (what flight to run) stops the node at
start with one line. Integers are accepted for float parameters.
"""

from __future__ import annotations

import math
from typing import Any, Callable

from rcl_interfaces.msg import ParameterDescriptor


def _type_error(value: Any, default: Any) -> str | None:
    if isinstance(default, bool):
        return None if isinstance(value, bool) else "expected true or false"
    if isinstance(default, int):
        return None if isinstance(value, int) and not isinstance(value, bool) else "expected an integer"
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return "expected a number"
        return None if math.isfinite(value) else "expected a finite number"
    if isinstance(default, str):
        return None if isinstance(value, str) else "expected a string"
    if isinstance(default, list):
        return None if isinstance(value, (list, tuple)) else "expected a list"
    return None


def declare(node, name: str, default: Any, description: str = "",
            check: Callable[[Any], str | None] | None = None, fatal: bool = False) -> Any:
    """Declare ``name`` on ``node`` and return its validated value (the default if malformed).

    ``check(value)`` returns None when the value is acceptable, else the reason it is not.
    ``fatal``: a malformed value ends the node instead (``SystemExit`` with one line naming the
    parameter), for parameters whose default would silently run another flight (scenario, UAV
    count, case, rate, policy).
    """
    descriptor = ParameterDescriptor(description=description, dynamic_typing=True)
    value = node.declare_parameter(name, default, descriptor).value
    why = _type_error(value, default)
    if why is None and check is not None:
        why = check(value)
    if why is not None and fatal:
        raise SystemExit(f"{node.get_name()}: parameter {name}: {why}, got {value!r}")
    if why is not None:
        node.get_logger().error(f"parameter {name}: {why}, got {value!r}; using the default {default!r}")
        return default
    if isinstance(default, float):
        return float(value)
    if isinstance(default, list):
        return list(value)
    return value


def positive(value) -> str | None:
    return None if value > 0 else "must be > 0"


def non_negative(value) -> str | None:
    return None if value >= 0 else "must be >= 0"


def at_least(minimum) -> Callable[[Any], str | None]:
    def check(value):
        return None if value >= minimum else f"must be >= {minimum}"
    return check


def one_of(*choices) -> Callable[[Any], str | None]:
    def check(value):
        return None if value in choices else f"must be one of {', '.join(map(str, choices))}"
    return check


def values(node) -> dict[str, Any]:
    """Every parameter of ``node`` by name, as it holds them now (for a run record)."""
    return {name: p.value for name, p in sorted(node.get_parameters_by_prefix("").items())}
