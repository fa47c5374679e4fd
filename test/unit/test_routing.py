"""Route guidance: the batched route trace equals the one-UAV-at-a-time trace it replaced (edge
cells, gaps and UAVs with no downhill step included, on windows of int8 and int16 moves), a lone
UAV is guided as in a batch, and a batch keeps its fields cached."""

from __future__ import annotations

import numpy as np
import pytest

from uav_nav_policy.policies import routing
from uav_nav_policy.policies.routing import NEIGHBOURS, STRAIGHT_SLACK, TRACE_M, Raster, RouteFields


def pursue_one(fields: RouteFields, position, field, row, col, here):
    """The former per-UAV trace: clipped neighbour indices, a Python loop over the steps."""
    raster, res = fields.raster, fields.raster.resolution_m
    path = []
    for _ in range(int(TRACE_M / res)):
        r = np.clip(row + NEIGHBOURS[:, 0], 0, raster.rows - 1)
        c = np.clip(col + NEIGHBOURS[:, 1], 0, raster.cols - 1)
        best = int(np.argmin(field[r, c]))
        if not field[r[best], c[best]] < field[row, col]:
            break
        row, col = int(r[best]), int(c[best])
        path.append((row, col))
    if not path:
        return position
    cells = np.array(path)
    points = raster.centre_of(cells[:, 0], cells[:, 1])
    remaining = field[cells[:, 0], cells[:, 1]].astype(float)
    direct = fields.line_cost(np.repeat(position[None], len(points), axis=0), points)
    in_sight = direct <= STRAIGHT_SLACK * (here - remaining) + 2 * res
    k = int(np.flatnonzero(in_sight)[-1]) if in_sight.any() else 0
    step = points[k] - position
    length = float(np.hypot(*step))
    return points[k] if length < 1e-9 else position + step / length * (length + remaining[k])


def world(seed: int, resolution_m: float = 5.0) -> RouteFields:
    """A 300 m x 200 m raster with random coverage holes (gaps cost more) and impassable walls."""
    rng = np.random.default_rng(seed)
    raster = Raster.over(0.0, 300.0, 0.0, 200.0, resolution_m)
    centres = raster.centres()
    cost = np.ones((raster.rows, raster.cols))
    for _ in range(6):
        hole = rng.uniform([0, 0], [300, 200])
        cost[np.hypot(*(centres - hole).transpose(2, 0, 1)) < rng.uniform(15, 45)] = routing.GAP_COST
    passable = rng.random(cost.shape) > 0.03
    return RouteFields(raster, cost, passable, cost == 1.0)


MOVES = {5.0: np.int8, 1.3: np.int8, 1.28: np.int16, 1.0: np.int16}
"""The moves' type by raster: trace windows of 35, 125, 127 and 163 cells (int8 holds offsets up
to a 126-cell window's diagonal, 127)."""


@pytest.mark.parametrize("seed, resolution_m", [(0, 5.0), (1, 5.0), (2, 5.0), (3, 5.0), (4, 1.3), (5, 1.28), (6, 1.0)])
def test_the_batched_trace_equals_the_one_uav_trace(seed, resolution_m):
    fields = world(seed, resolution_m)
    rng = np.random.default_rng(100 + seed)
    position = rng.uniform([0, 0], [300, 200], size=(60, 2))
    position[:6] = [[0, 0], [300, 200], [0, 200], [300, 0], [150, 0], [0, 100]]   # edge cells
    goal = rng.uniform([0, 0], [300, 200], size=(60, 2))
    out, here = fields.guide(position, goal)
    row, col = fields.raster.cell_of(position)
    straight = fields.line_cost(position, goal)
    detoured = 0
    for m in range(len(position)):
        field = fields.field(goal[m])
        assert here[m] == field[row[m], col[m]]
        if np.isfinite(here[m]) and straight[m] > STRAIGHT_SLACK * here[m] + 2 * fields.raster.resolution_m:
            detoured += 1
            expected = pursue_one(fields, position[m], field, int(row[m]), int(col[m]), here[m])
        else:
            expected = goal[m]
        assert np.array_equal(out[m], expected), m
    assert detoured > 5
    assert fields._route(goal[0]).moves.dtype == MOVES[resolution_m]


def test_a_line_costs_the_same_alone_and_among_longer_lines():
    """Cell costs that are not integers round by the order they are summed in: a line's samples
    are summed in order whatever the other lines of the call."""
    fields = world(0)
    fields._line_costs = np.where(np.isfinite(fields._line_costs), fields._line_costs * 1.05, np.inf)
    rng = np.random.default_rng(3)
    start, end = rng.uniform([0, 0], [300, 200], size=(2, 200, 2))
    together = fields.line_cost(start, end)
    alone = np.concatenate([fields.line_cost(start[m:m + 1], end[m:m + 1]) for m in range(len(start))])
    assert np.array_equal(together, alone)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the bad lines' NaNs
def test_a_line_from_a_bad_position_costs_nan_and_leaves_the_others_alone():
    """A UAV whose observation went bad (NaN or inf) gets a non-finite cost, not an exception
    that would hold every UAV of its batch."""
    fields = world(0)
    start = np.array([[10.0, 10.0], [np.nan, 5.0], [np.inf, 0.0], [200.0, 150.0]])
    end = np.array([[250.0, 180.0], [100.0, 100.0], [50.0, 50.0], [20.0, 30.0]])
    cost = fields.line_cost(start, end)
    assert not np.isfinite(cost[1:3]).any()
    assert np.array_equal(cost[[0, 3]], fields.line_cost(start[[0, 3]], end[[0, 3]]))


def test_a_lone_uav_is_guided_as_in_a_batch():
    """A node's one UAV costs its whole route's lines of sight in one call (``SIGHT_LINES``), a
    batch four route points at a time: each line's cost is its own, so both aim alike."""
    fields = world(5)
    rng = np.random.default_rng(7)
    position, goal = rng.uniform([0, 0], [300, 200], size=(2, 40, 2))
    out, here = fields.guide(position, goal)
    alone = [fields.guide(position[m:m + 1], goal[m:m + 1]) for m in range(len(goal))]
    assert np.array_equal(np.concatenate([a[0] for a in alone]), out)
    assert np.array_equal(np.concatenate([a[1] for a in alone]), here)
    assert not np.array_equal(out, goal)   # some detoured


def test_a_field_read_for_its_costs_computes_no_downhill_moves():
    """A routes follower reads cost-to-go only: the moves a trace needs wait for a trace."""
    fields = world(0)
    goal = np.array([250.0, 150.0])
    fields.field(goal)
    assert fields._route(goal)._moves is None
    fields.guide(np.array([[10.0, 10.0]]), goal[None])
    assert fields._route(goal)._moves is not None


def test_a_batch_with_more_destinations_than_the_cache_keeps_them_all(monkeypatch):
    """Evicting a destination a batch still flies to would recompute its Dijkstra every step."""
    from scipy.sparse import csgraph

    monkeypatch.setattr(routing, "MAX_FIELDS", 4)
    fields = world(0)
    goal = np.random.default_rng(1).uniform([0, 0], [300, 200], size=(10, 2))
    position = np.full((10, 2), 150.0)
    searches = []
    original = csgraph.dijkstra
    monkeypatch.setattr(csgraph, "dijkstra", lambda *a, **k: searches.append(1) or original(*a, **k))
    first, _ = fields.guide(position, goal)
    again, _ = fields.guide(position, goal)
    assert len(searches) == 10 and np.array_equal(first, again)


def test_policies_of_one_shipped_model_share_their_route_fields_and_a_goal_prepares_its_own():
    """A container's hosted UAVs load one shipped model: one numpy form, one set of route fields
    between them, each destination's field computed as its goal arrives (``prepare``)."""
    from uav_msgs_py.scenario import load_scenario
    from uav_nav_policy.policies import rltcw
    from uav_nav_policy.policies.registry import make_policy

    scenario = load_scenario("paper")
    first, second = (make_policy("rltcw-sp", agents=5) for _ in range(2))
    assert first.model is second.model
    for policy in (first, second):
        policy.reset(scenario, 1, 1)
    goal = np.array([321.0, 123.0])
    first.prepare(goal)
    fields = second.routes()
    assert fields is first.routes()
    assert (round(goal[0], 2), round(goal[1], 2)) in fields._fields
    # a model trained here (torch) keeps fields of its own: its SINR network may learn in place
    torch_policy = make_policy("rltcw-sp", agents=5, trainable=True)
    torch_policy.reset(scenario, 1, 1)
    assert torch_policy.routes() is not fields
    assert all(model is not torch_policy.model for model, _ in rltcw.SHARED_ROUTES.values())


def test_a_raster_keeps_its_minimum_cell_and_caps_its_cell_count():
    from uav_msgs_py.scenario import Area

    paper, city = Area(0.0, 400.0, 0.0, 300.0), Area(0.0, 3000.0, 0.0, 3000.0)
    assert routing.raster_resolution(paper) == routing.MIN_RESOLUTION_M
    follower = (routing.FOLLOWER_CELLS, routing.FOLLOWER_MIN_RESOLUTION_M)
    assert routing.raster_resolution(paper, *follower) == 2.0
    side = routing.raster_resolution(city, *follower)
    assert side > 2.0 and (3000.0 / side) ** 2 == pytest.approx(routing.FOLLOWER_CELLS)
