"""Routes over a coverage raster: Dijkstra cost-to-go fields and the point a route leads to.

A raster of per-cell costs (1 a metre in coverage, more near its edge and in gaps) over the
passable cells (coverage grown by what a UAV crosses between two connectivity checks) becomes an
8-connected grid graph (``grid_graph``, which the privileged oracle's planner builds on the true
coverage map, ``uav_harness.planner``). ``RouteFields.guide`` turns a UAV's position and
destination into the point its route leads to: the destination itself where the straight line
is as cheap as the route, else a point along the route's first stretch that the UAV can fly
straight to. The learned navigator runs it on the coverage its own SINR network predicts from
the GBS positions (``predicted_routes``, used by ``RltcwPolicy.routes``), so it steers round the
holes it believes in instead of hovering at them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from uav_cellular_model.coverage import crossable

if TYPE_CHECKING:
    from scipy.sparse import csr_matrix
# scipy is imported where a graph is built or searched: a policy node's module import stays
# light, and only a node that routes pays for it, on its first route.

GAP_COST = 6.0
"""Cost per metre outside coverage relative to inside: routes cross gaps only where they must."""
EDGE_COST = 2.0
"""Cost per metre near the threshold (the caller says which cells): routes keep off borders."""
STRAIGHT_SLACK = 1.02
"""The straight line counts as the route where its cost is within 2 % (plus two cells) of it."""
TRACE_M = 80.0
"""How far along the route the guide point may lie."""
MAX_FIELDS = 512
"""Cost-to-go fields kept per raster (one per destination); the oldest go first."""
FIELD_LISTS = 8
"""Arrays of destinations whose fields are kept listed (a batch's goals, and its flying UAVs')."""
SIGHT_CHUNK = 4
"""Route points a UAV's line of sight is tested on at once, farthest first (``_pursue``)..."""
SIGHT_LINES = 64
"""...or more, up to the whole traced route, while this many lines are costed at once: a few
UAVs (a node's one) settle their routes in one call instead of one a chunk."""
NEIGHBOURS = np.array([(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1)])


def downhill_moves(padded: np.ndarray, side: int) -> np.ndarray:
    """Each cell's step down a padded field (rows, cols) as a flat offset in a window ``side``
    cells wide: to its lowest neighbour in NEIGHBOURS (the first of equals), 0 where none is lower
    than the cell or on the outer ring (which no traced route reaches). Computed once a field, so
    a trace is one gather a step."""
    rows, cols = padded.shape
    inner = padded[1:-1, 1:-1]
    around = np.stack([padded[1 + dr:rows - 1 + dr, 1 + dc:cols - 1 + dc] for dr, dc in NEIGHBOURS])
    best = around.argmin(axis=0)
    lower = np.take_along_axis(around, best[None], axis=0)[0] < inner
    offsets = NEIGHBOURS[:, 0] * side + NEIGHBOURS[:, 1]   # from -(side + 1) to side + 1
    jump = offsets.astype(next(t for t in (np.int8, np.int16, np.int32) if side + 1 <= np.iinfo(t).max))
    moves = np.zeros(padded.shape, dtype=jump.dtype)   # int8 while a window is at most 126 cells wide
    moves[1:-1, 1:-1] = np.where(lower, jump[best], 0)
    return moves


class RouteField:
    """One destination's padded cost-to-go field (rows, cols), and its ``downhill_moves`` in
    windows ``side`` cells wide, computed when a route is first traced on it: a follower that only
    reads costs (``planner: routes``, on the finer raster) never pays for them."""

    __slots__ = ("cost", "side", "_moves")

    def __init__(self, cost: np.ndarray, side: int):
        self.cost, self.side, self._moves = cost, side, None

    @property
    def moves(self) -> np.ndarray:
        if self._moves is None:
            self._moves = downhill_moves(self.cost, self.side)
        return self._moves


@dataclass(frozen=True)
class Raster:
    """A grid over the area; cell (row, col) is centred at (x0 + col * res, y0 + row * res)."""

    x0: float
    y0: float
    resolution_m: float
    rows: int
    cols: int

    @classmethod
    def over(cls, x_min: float, x_max: float, y_min: float, y_max: float,
             resolution_m: float) -> "Raster":
        cols = max(1, int(np.ceil((x_max - x_min) / resolution_m)))
        rows = max(1, int(np.ceil((y_max - y_min) / resolution_m)))
        return cls(x_min + resolution_m / 2, y_min + resolution_m / 2, resolution_m, rows, cols)

    def centres(self) -> np.ndarray:
        """Cell centres (rows, cols, 2)."""
        xs = self.x0 + self.resolution_m * np.arange(self.cols)
        ys = self.y0 + self.resolution_m * np.arange(self.rows)
        return np.stack(np.meshgrid(xs, ys), axis=-1)

    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row and column (...) of the cell holding each position (..., 2), clipped to the raster."""
        # np.maximum then np.minimum: what np.clip computes, without its Python layers
        col = np.rint((xy[..., 0] - self.x0) / self.resolution_m).astype(np.int64)
        row = np.rint((xy[..., 1] - self.y0) / self.resolution_m).astype(np.int64)
        return np.minimum(np.maximum(row, 0), self.rows - 1), np.minimum(np.maximum(col, 0), self.cols - 1)

    def centre_of(self, row: np.ndarray, col: np.ndarray) -> np.ndarray:
        return np.stack([self.x0 + self.resolution_m * col, self.y0 + self.resolution_m * row], axis=-1)


def cell_costs(margin_db: np.ndarray, edge_margin_db: float) -> np.ndarray:
    """Per-cell cost a metre from the SINR margin over the threshold: gaps, borders, inside."""
    return np.where(margin_db < 0, GAP_COST, np.where(margin_db < edge_margin_db, EDGE_COST, 1.0))


def grid_graph(cost: np.ndarray, passable: np.ndarray, resolution_m: float
               ) -> tuple[csr_matrix, np.ndarray]:
    """The 8-connected graph of the passable cells (edge weight: mean cell cost x length) and the
    node index of every cell (-1 where impassable)."""
    from scipy.sparse import coo_matrix

    rows, cols = passable.shape
    index = -np.ones(passable.shape, dtype=np.int64)
    index[passable] = np.arange(int(passable.sum()))
    src, dst, weight = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = index[r0:r1, c0:c1]
        b = index[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        both = (a >= 0) & (b >= 0)
        mean = 0.5 * (cost[r0:r1, c0:c1] + cost[r0 + dr:r1 + dr, c0 + dc:c1 + dc])
        src.append(a[both])
        dst.append(b[both])
        weight.append(mean[both] * resolution_m * np.hypot(dr, dc))
    src, dst, weight = np.concatenate(src), np.concatenate(dst), np.concatenate(weight)
    n = int(passable.sum())
    graph = coo_matrix((np.concatenate([weight, weight]),
                        (np.concatenate([src, dst]), np.concatenate([dst, src]))), shape=(n, n))
    return graph.tocsr(), index


class RouteFields:
    """Cost-to-go fields over one raster's passable cells, one per destination (cached); the
    cells ``covered`` (predicted in coverage) are where a route's gaps end (``launch``)."""

    def __init__(self, raster: Raster, cost: np.ndarray, passable: np.ndarray, covered: np.ndarray):
        self.raster, self.cost, self.passable, self.covered = raster, cost, passable, covered
        self.graph, self.index = grid_graph(cost, passable, raster.resolution_m)
        self._line_costs = np.where(passable, cost, np.inf).ravel()
        """Each cell's cost a metre to a straight line, inf where impassable (one gather a sample)."""
        self._cells = np.argwhere(passable)
        self.trace_cells = int(TRACE_M / raster.resolution_m)
        self._pad = self.trace_cells + 1
        """Each field is kept inside a border of inf this wide: a route traced from any cell stays
        in the window around it, and never steps off the raster."""
        self._fields: dict[tuple[float, float], RouteField] = {}
        """Padded fields by destination."""
        self._max_fields = MAX_FIELDS
        self._field_lists: dict[bytes, list[RouteField]] = {}
        """The fields of a whole array of destinations (a batch's goals, the same every step), so
        that a step looks them up once instead of once a UAV."""

    def field(self, goal: np.ndarray) -> np.ndarray:
        """Route cost (rows, cols) from every cell to ``goal`` (2,); inf where no route exists.

        A destination outside the passable cells is reached from the passable cell nearest it."""
        w = self._pad
        return self._route(goal).cost[w:-w, w:-w]

    def _route(self, goal: np.ndarray) -> RouteField:
        """The padded field to ``goal`` (2,) (cached)."""
        from scipy.sparse.csgraph import dijkstra

        key = (round(float(goal[0]), 2), round(float(goal[1]), 2))
        if key in self._fields:
            return self._fields[key]
        w = self._pad
        padded = np.full((self.raster.rows + 2 * w, self.raster.cols + 2 * w), np.inf, dtype=np.float32)
        out = padded[w:-w, w:-w]
        if len(self._cells):
            row, col = self.raster.cell_of(np.asarray(goal, dtype=float))
            offset = 0.0
            if not self.passable[row, col]:
                gap = np.hypot(*(self._cells - [row, col]).T)
                row, col = self._cells[int(np.argmin(gap))]
                offset = float(gap.min()) * self.raster.resolution_m * GAP_COST
            out[self.passable] = dijkstra(self.graph, indices=int(self.index[row, col])) + offset
        if len(self._fields) >= self._max_fields:
            self._fields.pop(next(iter(self._fields)))
        self._fields[key] = RouteField(padded, 2 * w + 1)
        return self._fields[key]

    def _fields_of(self, goal: np.ndarray) -> list[RouteField]:
        """The padded field of each destination in ``goal`` (M, 2)."""
        key = np.asarray(goal, dtype=float).tobytes()
        fields = self._field_lists.get(key)
        if fields is None:
            if len(self._field_lists) >= FIELD_LISTS:
                self._field_lists.pop(next(iter(self._field_lists)))
            fields = self._field_lists[key] = [self._route(g) for g in goal]
        return fields

    def line_cost(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """Cost (M,) of flying straight from ``start`` to ``end`` (M, 2) over the cell costs
        (inf through impassable cells), each line sampled every cell on its own and its samples
        summed in order (an accumulation: numpy's pairwise sum would round by the array's width,
        the longest line's), so a line's cost does not depend on the lines it is computed with."""
        length = np.hypot(*(end - start).T)
        count = np.ceil(length / self.raster.resolution_m).astype(np.int64) + 1   # samples a line
        k = np.arange(int(count.max(initial=1)))
        t = np.minimum(k[:, None] / np.maximum(count - 1, 1), 1.0)              # (samples, M)
        points = start + t[..., None] * (end - start)
        row, col = self.raster.cell_of(points)
        cost = self._line_costs.take(row * self.raster.cols + col)
        last = np.minimum(np.maximum(count - 1, 0), len(k) - 1)   # a NaN line's count is no index
        total = np.cumsum(cost, axis=0)[last, np.arange(len(count))]
        return total / count * length

    def guide(self, position: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The point (M, 2) each UAV's route leads to from ``position`` toward ``goal`` (M, 2),
        and the route's remaining cost (M,) (inf where no route is known).

        The goal where flying straight costs no more than the route (or no route is known);
        otherwise the farthest point of the route's next ``TRACE_M`` that the UAV can fly straight
        to at the route's cost, pushed out along that line to the route's remaining cost so that
        the distance a value network reads stays the route's."""
        out = np.array(goal, dtype=float, copy=True)
        res = self.raster.resolution_m
        # keep every destination in flight cached: evicting one a batch still flies to would
        # recompute its Dijkstra at every step
        self._max_fields = max(self._max_fields, 2 * len(goal))
        fields = self._fields_of(goal)
        row, col = self.raster.cell_of(position)
        w = self._pad
        here = np.array([f.cost[r + w, c + w] for f, r, c in zip(fields, row, col)], dtype=float)
        straight = self.line_cost(position, goal)
        detour = np.flatnonzero(np.isfinite(here) & (straight > STRAIGHT_SLACK * here + 2 * res))
        if len(detour):
            out[detour] = self._pursue([fields[m] for m in detour], position[detour], row[detour],
                                       col[detour], here[detour])
        return out, here

    def launch(self, position: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where each UAV's route (M, 2 positions and goals) first leaves the coverage it is
        predicted over, within its next ``TRACE_M``: the last covered point before that gap
        (M, 2), and the gap's length along the route (M,; 0 where the traced route stays
        covered, the point then the position itself)."""
        fields = self._fields_of(goal)
        row, col = self.raster.cell_of(position)
        path_r, path_c, taken = self._trace(fields, row, col)
        w = self._pad
        path_r, path_c = path_r + (row - w)[:, None], path_c + (col - w)[:, None]
        gap = taken & ~self.covered[path_r, path_c]
        first = np.argmax(gap, axis=1)
        k = np.arange(gap.shape[1])[None]
        beyond = taken & ~gap & (k > first[:, None])
        crossed = gap.any(axis=1) & beyond.any(axis=1)
        last = np.argmax(beyond, axis=1)
        m = np.arange(len(fields))
        points = self.raster.centre_of(path_r, path_c)
        edge = np.where((first > 0)[:, None], points[m, np.maximum(first - 1, 0)], position)
        hops = np.hypot(*np.diff(np.concatenate([edge[:, None], points], axis=1), axis=1).transpose(2, 0, 1))
        length = np.where((k >= first[:, None]) & (k <= last[:, None]), hops, 0.0).sum(axis=1)
        return np.where(crossed[:, None], edge, position), np.where(crossed, length, 0.0)

    def _trace(self, fields: list[RouteField], row: np.ndarray, col: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each UAV's route (its padded field, and its cell) followed downhill for
        ``TRACE_M``: the window cells (M, steps) of the path, in the window of the field round
        its UAV (window cell (w, w) is the UAV's), and which steps moved (all UAVs at once). A
        route stops where no neighbour is lower and stays stopped."""
        steps, w = self.trace_cells, self._pad
        side = 2 * w + 1
        moves = np.stack([f.moves[r:r + side, c:c + side] for f, r, c in zip(fields, row, col)]).reshape(-1)
        base = np.arange(len(fields)) * (side * side)
        path = np.empty((steps + 1, len(fields)), dtype=np.int64)   # flat cells of the stacked windows
        path[0] = base + (w * side + w)
        for k in range(steps):
            np.add(path[k], moves.take(path[k]), out=path[k + 1])
        taken = (path[1:] != path[:-1]).T
        path_r, path_c = np.divmod((path[1:] - base).T, side)
        return path_r, path_c, taken

    def _pursue(self, fields: list[RouteField], position: np.ndarray, row: np.ndarray, col: np.ndarray,
                here: np.ndarray) -> np.ndarray:
        """For each of M UAVs (its padded field, position, cell and route cost): follow the field
        downhill for up to TRACE_M and aim at the farthest point in sight (all UAVs at once)."""
        w = self._pad
        m = np.arange(len(fields))
        path_r, path_c, taken = self._trace(fields, row, col)
        path_r, path_c = path_r + row[:, None], path_c + col[:, None]   # padded cells
        remaining = np.stack([f.cost[r, c] for f, r, c in zip(fields, path_r, path_c)]).astype(float)
        points = self.raster.centre_of(path_r - w, path_c - w)
        k = self._farthest_in_sight(position, points, remaining, taken, here)
        aim, rest = points[m, k], remaining[m, k]
        step = aim - position
        length = np.hypot(step[:, 0], step[:, 1])
        ahead = position + step / np.maximum(length, 1e-300)[:, None] * (length + rest)[:, None]
        out = np.where((length < 1e-9)[:, None], aim, ahead)
        return np.where(taken[:, :1], out, position)

    def _farthest_in_sight(self, position: np.ndarray, points: np.ndarray, remaining: np.ndarray,
                           taken: np.ndarray, here: np.ndarray) -> np.ndarray:
        """The farthest step (M,) of each traced route (points (M, steps, 2), their remaining cost;
        ``taken`` a prefix of each row) that the UAV can fly straight to at the route's cost (0
        where none). Lines are costed a chunk of steps at a time from each route's end
        (``SIGHT_CHUNK``, more for a few UAVs: ``SIGHT_LINES``), and only for UAVs still without a
        point in sight: a route that runs straight is settled by its first chunk (each line's cost
        is its own, so the answer is what costing every line gives)."""
        res = self.raster.resolution_m
        k = np.zeros(len(points), dtype=np.int64)
        open_ = np.flatnonzero(taken[:, 0])
        end = taken.sum(axis=1)
        chunk = min(points.shape[1], max(SIGHT_CHUNK, SIGHT_LINES // max(len(open_), 1)))
        back = np.arange(chunk)
        while len(open_):
            idx = end[open_, None] - 1 - back          # farthest first
            valid = idx >= 0
            idx = np.maximum(idx, 0)
            rows = open_[:, None]
            direct = self.line_cost(np.repeat(position[open_], chunk, axis=0),
                                    points[rows, idx].reshape(-1, 2)).reshape(idx.shape)
            in_sight = valid & (direct <= STRAIGHT_SLACK * (here[rows] - remaining[rows, idx]) + 2 * res)
            found = in_sight.any(axis=1)
            k[open_[found]] = idx[found, np.argmax(in_sight[found], axis=1)]
            end[open_] -= chunk
            open_ = open_[~found & (end[open_] > 0)]
        return k


PREDICTED_CELLS = 40_000
"""Cells of the raster a navigator predicts coverage on (5 m cells on the paper's area)."""
MIN_RESOLUTION_M = 5.0
FOLLOWER_CELLS = 250_000
FOLLOWER_MIN_RESOLUTION_M = 2.0
"""The raster of ``planner: routes``, which times its crossings to where coverage ends: the
oracle's 2 m cells up to this many (on the radio family's validation draws, flown over the true
coverage, 5 m cells reached SR 0.41 where the oracle reaches 0.64; docs/results_notes.md)."""
GAP_PROBABILITY = 0.5
"""Cells whose predicted P(disconnected) reaches this are gaps (by default: where the network
expects disconnection more than not; ``planner: routes`` may draw its holes wider)."""
EDGE_PROBABILITY = 0.2
"""Cells whose predicted P(disconnected) reaches this (but not ``GAP_PROBABILITY``) are coverage borders."""
PREDICTED_GAP_COST = 20.0
"""A navigator's gap cost: it crosses a gap it predicts only to save 20 times the gap's length.
A crossing needs the check instants timed to a step and the prediction to be right; a detour
costs only time (the oracle, which knows the map and its timing, uses GAP_COST)."""


def raster_resolution(area, cells: int = PREDICTED_CELLS, min_resolution_m: float = MIN_RESOLUTION_M) -> float:
    """The cell side (m) of a raster over ``area`` with at most about ``cells`` cells."""
    width, height = area.x_max - area.x_min, area.y_max - area.y_min
    return max(min_resolution_m, float(np.sqrt(width * height / cells)))


def predicted_routes(area, disconnected: Callable[[np.ndarray], np.ndarray], max_speed_mps: float,
                     window_s: float, gap_cost: float = PREDICTED_GAP_COST,
                     gap_probability: float = GAP_PROBABILITY, resolution_m: float | None = None) -> RouteFields:
    """Route fields over the coverage a navigator predicts: ``disconnected`` maps positions
    (N, 2) to P(SINR below the threshold) (N,); cells from ``gap_probability`` on are gaps,
    crossable as the case generator's are (``coverage.crossable``), at ``gap_cost`` a metre. The
    raster's cells are ``resolution_m`` wide (default: ``raster_resolution(area)``)."""
    res = raster_resolution(area) if resolution_m is None else resolution_m
    raster = Raster.over(area.x_min, area.x_max, area.y_min, area.y_max, res)
    p_off = disconnected(raster.centres().reshape(-1, 2)).reshape(raster.rows, raster.cols)
    covered = p_off < gap_probability
    cost = np.where(covered, np.where(p_off >= EDGE_PROBABILITY, EDGE_COST, 1.0), gap_cost)
    return RouteFields(raster, cost, crossable(covered, res, max_speed_mps, window_s), covered)
