"""Shared test helpers: where the shared data lives, and ``need`` for tests that use it."""

import os
import shutil
import struct
import tempfile
from pathlib import Path

import pytest

# The parsed-chart cache of the tests (and of the commands they run) is a folder of this session,
# never the user's cache: a test cannot be served an entry that an earlier session left.
_CACHE = tempfile.mkdtemp(prefix="shoreviz-test-cache-")
os.environ["SHOREVIZ_CACHE_DIR"] = _CACHE
os.environ.pop("SHOREVIZ_NO_CACHE", None)


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(_CACHE, ignore_errors=True)

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
ENC = SHARED / "data" / "enc"
PHOTOS = SHARED / "data" / "photos"
MD = ENC / "US5MD1MC" / "US5MD1MC.000"
WA = ENC / "US5WA22M" / "US5WA22M.000"


def in_ci() -> bool:
    """True when running under CI (the ``CI`` environment variable is set and not empty)."""
    return bool(os.environ.get("CI"))


def need(path: Path) -> Path:
    """``path`` if it exists; otherwise skip the test, or fail it under CI.

    The data-dependent tests use the read-only shared data in ``../shared/data`` beside the
    repository. A developer without it gets skips; CI (``CI`` set) must have it, so there a
    missing file is a failure rather than a silent skip.
    """
    if not path.exists():
        if in_ci():
            pytest.fail(f"shared data not found in CI: {path} (CI needs ../shared/data beside the repository; "
                        f"unset CI to skip the data tests instead)", pytrace=False)
        pytest.skip(f"shared data not found: {path}")
    return path


def undecodable_copy(photo: Path, out: Path) -> Path:
    """A copy of ``photo`` whose header and metadata are intact but whose pixels cannot be decoded:
    the frame header (SOF) points every component at quantisation table 3, which is never defined."""
    data = bytearray(photo.read_bytes())
    i = 2
    while data[i + 1] not in (0xC0, 0xC1, 0xC2):  # walk the marker segments to the frame header
        assert data[i] == 0xFF
        i += 2 + struct.unpack(">H", data[i + 2:i + 4])[0]
    for c in range(data[i + 9]):
        data[i + 10 + 3 * c + 2] = 3
    out.write_bytes(bytes(data))
    return out


def run_here(capsys, monkeypatch, *args):
    """``shoreviz ARGS`` through the console-script entry point in this process (faster than a
    subprocess): (code, stdout, stderr)."""
    import sys

    from shoreviz.cli import main

    monkeypatch.setattr(sys, "argv", ["shoreviz", *map(str, args)])
    monkeypatch.setenv("COLUMNS", "200")
    code = 0
    try:
        main()
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else 1
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line_error(code, err, *words):
    """Exit code 2 and one message (soft-wrapped at most once), no traceback, naming ``words``."""
    assert code == 2, err
    assert "Traceback" not in err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) <= 2 and " ".join(lines).startswith("shoreviz: error:"), err
    for w in words:
        assert w in " ".join(lines), err
