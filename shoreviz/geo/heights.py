"""The charted shoreline's ellipsoidal height, from the options a user gives (no geoid model is built in)."""

from __future__ import annotations

from ..errors import InputError


def shore_height_m(shore_height_m: float | None, geoid_height_m: float | None, water_level_m: float = 0.0,
                   why: str = "") -> float:
    """``--shore-height``, or ``--geoid-height`` plus ``--water-level``: exactly one of the two.

    ``why``: added to the error when neither is given (what a wrong height does to this camera).
    """
    if shore_height_m is not None and geoid_height_m is not None:
        raise InputError("give either --shore-height or --geoid-height, not both")
    if shore_height_m is not None:
        return float(shore_height_m)
    if geoid_height_m is not None:
        return float(geoid_height_m) + float(water_level_m)
    raise InputError("the shoreline's ellipsoidal height is required: give --shore-height M, or "
                     "--geoid-height M [--water-level M]" + (f" ({why})" if why else ""))
