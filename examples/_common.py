"""Shared bits of the examples: where the repository, the shared data and recordings/ are."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run from a checkout: use this repository's shoreviz
    sys.path.insert(0, str(ROOT))
SHARED_DATA = ROOT.parent / "shared" / "data"
ENC = SHARED_DATA / "enc"
RECORDINGS = ROOT / "recordings"


def need(path: Path) -> Path:
    """``path``, or exit with one clear line if the shared data is missing."""
    if not path.exists():
        sys.exit(f"error: {path} not found: the examples need the shared data next to the repository "
                 f"({SHARED_DATA}; see its README)")
    return path
