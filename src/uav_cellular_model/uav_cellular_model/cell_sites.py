"""Base-station lists (OpenCellID's CSV, or a plain ``lat,lon[,height_m,tilt_deg]`` CSV) as GBS sites.

Cells are read row by row (a bad row raises ``CellListError`` naming the file, line and field),
projected from WGS84 to the ``map`` frame (x east, y north, metres, origin at the area's
south-west corner) by a transverse Mercator centred on the area, and cells within
``merge_radius_m`` of each other (the sectors of one mast) are merged into one site.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

OPENCELLID_COLUMNS = ("radio", "mcc", "net", "area", "cell", "unit", "lon", "lat", "range",
                      "samples", "changeable", "created", "updated", "averageSignal")
"""OpenCellID's export columns; its full export has them as a header, its per-country files not."""
PLAIN_COLUMNS = ("lat", "lon")
PLAIN_OPTIONAL = ("height_m", "tilt_deg")
RADIO_TYPES = ("GSM", "UMTS", "CDMA", "LTE", "NR")
MERGE_RADIUS_M = 30.0
"""Cells closer than this are one mast's sectors (OpenCellID places a cell where it was heard)."""


class CellListError(ValueError):
    """A cell list is unreadable or one of its rows is malformed; the message names file, line, field."""


@dataclass(frozen=True)
class Cell:
    """One row of a cell list."""

    line: int
    lat: float
    lon: float
    radio: str | None = None
    height_m: float | None = None
    tilt_deg: float | None = None


@dataclass(frozen=True)
class Sites:
    """GBS sites inside the area, and what was left out on the way."""

    xy: np.ndarray                   # (K, 2) map frame, metres
    height_m: np.ndarray | None      # (K,) where the file gives heights
    tilt_deg: np.ndarray | None      # (K,) where the file gives tilts
    cells_read: int
    cells_filtered: int              # dropped by the radio filter
    cells_outside: int               # dropped outside the area
    cells_merged: int                # cells that joined another one's site


def _number(path: Path, line: int, field: str, text: str, low: float, high: float) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or not low <= value <= high:
        raise CellListError(f"{path}:{line}: field '{field}': expected a number in [{low:g}, {high:g}],"
                            f" got {text!r}")
    return value


def _optional(path: Path, line: int, field: str, text: str | None, low: float,
              high: float) -> float | None:
    if text is None or text.strip() == "":
        return None
    return _number(path, line, field, text, low, high)


def read_cells(path: str | Path) -> list[Cell]:
    """Every cell of an OpenCellID CSV (with or without its header) or of a plain lat/lon CSV."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise CellListError(f"{path}: cannot read the cell list: {exc}") from exc
    rows = list(csv.reader(text.splitlines()))
    body = [(n, row) for n, row in enumerate(rows, start=1) if any(c.strip() for c in row)]
    if not body:
        raise CellListError(f"{path}: empty cell list")
    first_line, first = body[0]
    header = [c.strip() for c in first]
    if header[:len(OPENCELLID_COLUMNS)] == list(OPENCELLID_COLUMNS):
        return [_opencellid(path, n, row) for n, row in body[1:]]
    if first and first[0].strip().upper() in RADIO_TYPES and len(first) == len(OPENCELLID_COLUMNS):
        return [_opencellid(path, n, row) for n, row in body]
    if header[:2] == list(PLAIN_COLUMNS) and set(header[2:]) <= set(PLAIN_OPTIONAL):
        return [_plain(path, n, row, header) for n, row in body[1:]]
    raise CellListError(
        f"{path}:{first_line}: unknown format: expected OpenCellID's columns "
        f"({','.join(OPENCELLID_COLUMNS)}) or a header 'lat,lon[,height_m,tilt_deg]', got {first!r}")


def _opencellid(path: Path, line: int, row: list[str]) -> Cell:
    if len(row) != len(OPENCELLID_COLUMNS):
        raise CellListError(f"{path}:{line}: expected {len(OPENCELLID_COLUMNS)} fields "
                            f"({','.join(OPENCELLID_COLUMNS)}), got {len(row)}")
    radio = row[0].strip().upper()
    if radio not in RADIO_TYPES:
        raise CellListError(f"{path}:{line}: field 'radio': expected one of {', '.join(RADIO_TYPES)},"
                            f" got {row[0]!r}")
    lon = _number(path, line, "lon", row[6], -180.0, 180.0)
    lat = _number(path, line, "lat", row[7], -90.0, 90.0)
    return Cell(line, lat, lon, radio)


def _plain(path: Path, line: int, row: list[str], header: list[str]) -> Cell:
    if len(row) > len(header) or len(row) < 2:
        raise CellListError(f"{path}:{line}: expected the {len(header)} fields {','.join(header)},"
                            f" got {len(row)}")
    values = dict(zip(header, row))
    return Cell(line,
                _number(path, line, "lat", values["lat"], -90.0, 90.0),
                _number(path, line, "lon", values["lon"], -180.0, 180.0),
                height_m=_optional(path, line, "height_m", values.get("height_m"), 0.0, 1000.0),
                tilt_deg=_optional(path, line, "tilt_deg", values.get("tilt_deg"), -90.0, 90.0))


class LocalProjection:
    """WGS84 <-> map frame: transverse Mercator on the area's centre, shifted to its south-west corner."""

    def __init__(self, center_lat: float, center_lon: float, width_m: float, height_m: float):
        from pyproj import Transformer  # only the importer needs pyproj

        tmerc = (f"+proj=tmerc +lat_0={center_lat!r} +lon_0={center_lon!r} +k=1 +x_0=0 +y_0=0 "
                 "+ellps=WGS84 +units=m +no_defs")
        self._forward = Transformer.from_crs("EPSG:4326", tmerc, always_xy=True)
        self._inverse = Transformer.from_crs(tmerc, "EPSG:4326", always_xy=True)
        self.offset = np.array([width_m / 2.0, height_m / 2.0])

    def to_map(self, lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
        """Map-frame positions (N, 2) of WGS84 points."""
        x, y = self._forward.transform(np.asarray(lon, dtype=float), np.asarray(lat, dtype=float))
        return np.stack([x, y], axis=-1).reshape(-1, 2) + self.offset

    def to_wgs84(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lat, lon) of map-frame positions (N, 2)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2) - self.offset
        lon, lat = self._inverse.transform(xy[:, 0], xy[:, 1])
        return np.asarray(lat), np.asarray(lon)


def _clusters(xy: np.ndarray, radius_m: float) -> np.ndarray:
    """Label (N,) of each point's cluster: points joined by chains of gaps under ``radius_m``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pairs = cKDTree(xy).query_pairs(radius_m, output_type="ndarray") if len(xy) else np.empty((0, 2))
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(xy), len(xy)))
    return connected_components(graph, directed=False)[1]


def _site_mean(values: list[float | None], labels: np.ndarray, sites: int) -> np.ndarray | None:
    """Per-site mean of a per-cell value where any cell gives it (NaN where a site's cells don't)."""
    if all(v is None for v in values):
        return None
    data = np.array([np.nan if v is None else v for v in values])
    out = np.full(sites, np.nan)
    for s in range(sites):
        member = data[labels == s]
        if np.isfinite(member).any():
            out[s] = np.nanmean(member)
    return out


def sites_in_area(cells: list[Cell], projection: LocalProjection, width_m: float, height_m: float,
                  radios: set[str] | None = None, merge_radius_m: float = MERGE_RADIUS_M) -> Sites:
    """Merge co-sited cells of the chosen radios into GBS sites, keeping those inside the area."""
    kept = [c for c in cells if radios is None or c.radio is None or c.radio in radios]
    if not kept:
        return Sites(np.empty((0, 2)), None, None, len(cells), len(cells), 0, 0)
    xy = projection.to_map(np.array([c.lat for c in kept]), np.array([c.lon for c in kept]))
    labels = _clusters(xy, merge_radius_m)
    count = int(labels.max()) + 1
    site_xy = np.stack([xy[labels == s].mean(axis=0) for s in range(count)])
    heights = _site_mean([c.height_m for c in kept], labels, count)
    tilts = _site_mean([c.tilt_deg for c in kept], labels, count)
    inside = ((site_xy[:, 0] >= 0) & (site_xy[:, 0] <= width_m)
              & (site_xy[:, 1] >= 0) & (site_xy[:, 1] <= height_m))
    outside_cells = int((~inside[labels]).sum())
    return Sites(site_xy[inside],
                 None if heights is None else heights[inside],
                 None if tilts is None else tilts[inside],
                 cells_read=len(cells), cells_filtered=len(cells) - len(kept),
                 cells_outside=outside_cells,
                 cells_merged=len(kept) - outside_cells - int(inside.sum()))
