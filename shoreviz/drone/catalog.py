"""Chart selection: which cell of a folder or exchange set a photo is corrected against.

A chart source is one chart file (an S-57 cell or any OGR vector file), a folder of S-57
cells, or an S-57 exchange set (its ``CATALOG.031`` or the ``ENC_ROOT`` folder holding it).
In a folder or exchange set the cells are the base cells (``*.000``) anywhere below it;
GDAL applies the update files (``.001``...) lying beside each.

For each photo, :func:`select_cell` takes the footprint at the photo's initial angles and
picks, among the cells whose coverage (M_COVR with CATCOV = 1) contains it, the one of the
largest usage band (DSID INTU: 5 harbour, 6 berthing), then of the largest compilation
scale. When no cell contains the whole footprint, the cell covering most of it is used
and the selection says so.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely

from ..errors import ChartError
from ..sources.chart import chart_bounds, read_coverage, read_dataset_info
from ..sources.metadata import read_metadata
from .params import CorrectParams, Overrides
from .resolve import camera_at_photo
from .view import footprint_enu

CATALOG_NAME = "CATALOG.031"


@dataclass(frozen=True)
class Cell:
    """One chart file with what the selection needs to know about it."""

    path: str
    coverage: shapely.Geometry  # lon/lat: M_COVR CATCOV = 1, else the box of the data's extent
    usage_band: int | None = None
    scale: int | None = None

    def describe(self) -> str:
        """The cell in a few words: name, usage band, scale."""
        parts = [f"band {self.usage_band}"] if self.usage_band else []
        if self.scale:
            parts.append(f"1:{self.scale:,}")
        return Path(self.path).name + (f" ({', '.join(parts)})" if parts else "")


@dataclass(frozen=True)
class Selection:
    """The cell chosen for a photo and how much of the photo's footprint it covers."""

    cell: Cell
    covered_fraction: float  # of the footprint's area; 1.0 when the cell contains it

    def warning(self) -> tuple[str, str] | None:
        """(code, message) when the cell covers only part of the footprint."""
        if self.covered_fraction >= 1.0:
            return None
        return ("partial_chart_coverage", f"no chart cell covers the whole photo: {self.cell.describe()} covers "
                f"{100 * self.covered_fraction:.0f}% of its footprint, the rest has no charted shoreline")


def list_cells(source: str | os.PathLike) -> tuple[Path, ...]:
    """The chart files of a chart source (see the module docstring)."""
    p = Path(source)
    if not p.exists():
        raise ChartError(f"{p}: no such chart, folder or exchange set")
    if p.is_file() and p.name.upper() == CATALOG_NAME:
        p = p.parent
    if p.is_file():
        return (p,)
    cells = tuple(sorted(f for f in _walk(p) if f.suffix == ".000"))
    if not cells:
        raise ChartError(f"{p}: no S-57 cells (*.000) in the folder")
    return cells


def _walk(folder: Path):
    for root, _dirs, files in os.walk(folder, followlinks=True):
        for name in files:
            yield Path(root) / name


def read_cell(path: str | os.PathLike) -> Cell:
    """A chart file's coverage, usage band and scale (ChartError if GDAL cannot read it)."""
    coverage = read_coverage(path)
    if coverage is None:
        coverage = shapely.box(*chart_bounds(path))
    info = read_dataset_info(path)
    return Cell(str(path), coverage, info.usage_band, info.scale)


def open_catalog(source: str | os.PathLike) -> tuple[Cell, ...]:
    """Every cell of a chart source, read once."""
    return tuple(read_cell(p) for p in list_cells(source))


def photo_footprint(photo: str | os.PathLike, params: CorrectParams, overrides: Overrides = Overrides()
                    ) -> shapely.Polygon:
    """The photo's ground footprint at its initial angles, on the shoreline's height, in lon/lat."""
    shore_h = params.resolved_shore_height_m()
    at = camera_at_photo(read_metadata(photo), overrides, shore_h, params.frame)
    dz = shore_h - at.frame.h_m
    fp = footprint_enu(at.camera, at.initial_deg, dz)
    fp_lat, fp_lon, _ = at.frame.geodetic_from_enu(np.column_stack([fp, np.full(len(fp), dz)]))
    return shapely.Polygon(np.column_stack([fp_lon, fp_lat])).buffer(0)


def select_cell(cells: tuple[Cell, ...], footprint: shapely.Polygon) -> Selection | None:
    """The best cell for a footprint (module docstring), or None if no cell touches it."""
    best, best_key = None, None
    for cell in cells:
        if not cell.coverage.intersects(footprint):
            continue
        covered = 1.0 if cell.coverage.contains(footprint) else (
            cell.coverage.intersection(footprint).area / footprint.area)
        key = (covered, cell.usage_band or 0, -(cell.scale or np.inf))
        if best_key is None or key > best_key:
            best, best_key = Selection(cell, covered), key
    return best
