"""Coordinate reference systems given by a user (``--crs``, ``--at-crs``)."""

from __future__ import annotations

from pyproj import CRS
from pyproj.exceptions import CRSError

from ..errors import InputError

__all__ = ["parse_crs"]


def parse_crs(text: str | int | CRS, what: str = "--crs") -> CRS:
    """A pyproj CRS from 'EPSG:n', 'EPSG:a+b', a bare number, WKT or PROJ text; InputError when unknown."""
    if isinstance(text, CRS):
        return text
    s = str(text).strip()
    try:
        return CRS.from_epsg(int(s)) if s.isdigit() else CRS.from_user_input(s)
    except (CRSError, ValueError, TypeError):
        raise InputError(f"{what}: unknown coordinate reference system {s!r}") from None
