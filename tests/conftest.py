from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
ENC = SHARED / "data" / "enc"
PHOTOS = SHARED / "data" / "photos"
MD = ENC / "US5MD1MC" / "US5MD1MC.000"
WA = ENC / "US5WA22M" / "US5WA22M.000"


def need(path: Path) -> Path:
    if not path.exists():
        pytest.skip(f"shared data not found: {path}")
    return path
