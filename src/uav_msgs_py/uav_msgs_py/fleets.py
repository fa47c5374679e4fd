"""Dense fleets (pure): beyond the paper's 8 UAVs a fleet flies its dense-fleet setting, in which
each UAV observes more neighbours (its ORCA shield, ``rltcw``, then avoids all of them).

The paper flies 2-8 UAVs with J_n = 4 observed neighbours, and that stays the setting there. At
32 UAVs and more, four neighbours leave a UAV blind to the ones that close in next: with plain
ORCA in the paper's world, J_n = 10 took CR from 22.8 % to 10.6 % (docs/results.md, dense fleets).
"""

from __future__ import annotations

from dataclasses import replace

from uav_msgs_py.scenario import Scenario

PAPER_FLEET_MAX = 8
"""The largest fleet the paper flies; larger ones are dense."""
DENSE_OBSERVED_NEIGHBOURS = 10
"""J_n of a dense fleet's UAVs (at least; a scenario may ask for more)."""


def is_dense(agents: int) -> bool:
    """Whether a fleet of ``agents`` UAVs flies the dense-fleet setting."""
    return agents > PAPER_FLEET_MAX


def for_fleet(scenario: Scenario, agents: int) -> Scenario:
    """The scenario as a fleet of ``agents`` UAVs flies it: a dense fleet's UAVs observe at least
    ``DENSE_OBSERVED_NEIGHBOURS`` neighbours; up to 8 UAVs it is unchanged."""
    if not is_dense(agents) or scenario.uav.observed_neighbours >= DENSE_OBSERVED_NEIGHBOURS:
        return scenario
    return replace(scenario, uav=replace(scenario.uav, observed_neighbours=DENSE_OBSERVED_NEIGHBOURS))
