"""The reference-angle CSV that ``evaluate --reference`` reads and ``reference --csv`` and
``positions --reference-out`` write: a header with ``photo, yaw_deg, pitch_deg, roll_deg``
(other columns are kept and ignored); ``photo`` is matched by file name."""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path

from ..errors import InputError

__all__ = ["CSV_COLUMNS", "read_references"]

CSV_COLUMNS = ("photo", "yaw_deg", "pitch_deg", "roll_deg")


def read_references(path: str | os.PathLike) -> dict[str, tuple[float, float, float]]:
    """{photo file name: (yaw, pitch, roll)} from a reference CSV."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except OSError as e:
        raise InputError(f"{p}: cannot read the reference CSV ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise InputError(f"{p}: not a reference CSV (not UTF-8 text: byte {e.start})") from None
    reader = csv.DictReader(io.StringIO(text))
    absent = [c for c in CSV_COLUMNS if c not in (reader.fieldnames or ())]
    if absent:
        raise InputError(f"{p}: the reference CSV has no column {', '.join(absent)} "
                         f"(it needs {', '.join(CSV_COLUMNS)})")
    refs: dict[str, tuple[float, float, float]] = {}
    for row in reader:
        name = Path(row["photo"].strip()).name
        try:
            yaw, pitch, roll = (float(row[c]) for c in CSV_COLUMNS[1:])
        except (TypeError, ValueError):
            raise InputError(f"{p}, line {reader.line_num}: angles must be numbers ({row})") from None
        if not all(math.isfinite(a) for a in (yaw, pitch, roll)):
            raise InputError(f"{p}, line {reader.line_num}: angles must be finite numbers ({row})")
        if name in refs:
            raise InputError(f"{p}, line {reader.line_num}: a second reference for {name}")
        refs[name] = (yaw, pitch, roll)
    return refs
