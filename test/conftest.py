"""The suite's two tiers: ``test/unit`` (no processes: cores, files, the plan) and
``test/integration`` (real DDS between real processes, marked ``ros``).

``scripts/test.sh --fast`` runs the unit tier; ``scripts/test.sh`` runs both, as CI does. The
support modules beside this file (``ros_support``, ``mavlink_support``) are importable from both
tiers because pytest puts this folder, the conftest's, on the import path.
"""

from __future__ import annotations

from pathlib import Path

import pytest

INTEGRATION = Path(__file__).resolve().parent / "integration"


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "ros: runs real ROS 2 processes over DDS (test/integration)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if INTEGRATION in Path(str(item.fspath)).resolve().parents:
            item.add_marker(pytest.mark.ros)
