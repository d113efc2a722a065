"""A real browser: headless Chromium loads the web viewer for the demo recording.

The screenshot must show the photo and the chart line (pixel content, not just a file).
Needs Debian's chromium (installed by .ci/run) and the playwright package (test extra);
skipped where they are missing, except in CI where that is a failure.
"""

import base64
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.slow  # renders the 20 MP demo and drives Chromium

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _need_browser():
    import importlib.util

    if importlib.util.find_spec("playwright") is None:
        missing = "playwright"
    else:
        missing = None if CHROMIUM else "chromium"
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"{missing} is missing in CI (.ci/run installs it)")
        pytest.skip(f"{missing} not installed")


def _wait_port(port, timeout=30):
    t0 = time.time()
    while time.time() - t0 < timeout:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.3)
    raise TimeoutError(port)


def viewer_screenshot(rec: Path, done=lambda shot: False, timeout_s: float = 150, wait_s: float = 10,
                      viewport=(1600, 1000)):
    """Serve ``rec`` to the web viewer, load it in headless Chromium and screenshot it every
    ``wait_s`` until ``done(shot)`` or ``timeout_s``; the last screenshot (BGR)."""
    from playwright.sync_api import sync_playwright

    from shoreviz.recording import web_url

    web, grpc = _free_port(), _free_port()
    rerun = [sys.executable, "-m", "rerun"]
    server = subprocess.Popen(rerun + ["--serve-web", "--web-viewer-port", str(web), "--port", str(grpc), str(rec)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        _wait_port(web)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=[
                "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-sandbox",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--no-first-run", "--disable-quic"])
            page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
            page.goto(web_url(web, grpc))
            shot = None
            cdp = page.context.new_cdp_session(page)
            deadline = time.time() + timeout_s
            while time.time() < deadline:
                time.sleep(wait_s)
                data = base64.b64decode(cdp.send("Page.captureScreenshot", {"format": "png"})["data"])
                shot = _decode(data)
                if done(shot):
                    break
            browser.close()
        return shot
    finally:
        import signal

        os.killpg(server.pid, signal.SIGTERM)  # python -m rerun runs the viewer binary as a child
        server.wait(10)


def test_web_viewer_shows_photo_and_chart_line(tmp_path):
    _need_browser()
    import cv2

    rec = tmp_path / "demo.rrd"
    p = subprocess.run([sys.executable, "-m", "shoreviz", "demo", "--recording", str(rec), "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert rec.is_file()
    # the demo's photo is a colour JPEG (bluish water, warm land): the viewer must show it so
    photo = cv2.imread(str(tmp_path / "demo_photo.jpg"), cv2.IMREAD_UNCHANGED)
    colour_input = photo.ndim == 3 and float(np.median(_chroma(photo))) >= 8
    assert colour_input, "the demo photo is expected in colour"
    shot = viewer_screenshot(rec, lambda s: _has_photo_and_line(s, colour=colour_input))
    out = Path(os.environ.get("SHOREVIZ_SCREENSHOT", tmp_path / "viewer.png"))
    cv2.imwrite(str(out), shot)
    assert _has_photo_and_line(shot), f"viewer screenshot lacks the photo or the chart line: {out}"
    assert _has_photo_and_line(shot, colour=True), f"the photo shows without its colour: {out}"


def _decode(png: bytes):
    import cv2

    return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)


def _chroma(bgr):
    return bgr.max(axis=2).astype(int) - bgr.min(axis=2).astype(int)


def _has_photo_and_line(bgr, colour: bool = False) -> bool:
    """The photo (many mid-tone pixels in one block; with ``colour`` they must be tinted, as the
    input photo is, not grey) and the best chart line (cyan, 0,200,255 RGB)."""
    if bgr is None:
        return False
    b, g, r = (bgr[..., i].astype(int) for i in range(3))
    c = _chroma(bgr)
    mid = (r > 35) & (r < 225)
    # photo pixels: grey or tinted mid-tones; overlays (yellow edges, cyan line) have chroma > 150
    photo = mid & ((c >= 8) & (c < 90) if colour else (c < 90))
    cyan = (r < 80) & (g > 150) & (g < 240) & (b > 200)
    rows = np.flatnonzero(photo.sum(axis=1) > 150)  # wide runs: the photo, not UI text
    return len(rows) > 150 and int(cyan.sum()) > 300


if __name__ == "__main__":
    # python tests/test_browser.py REC.rrd OUT.png: a screenshot of the web viewer (for docs/img/)
    import cv2

    shot = viewer_screenshot(Path(sys.argv[1]), lambda s: _has_photo_and_line(s), timeout_s=180, wait_s=15)
    cv2.imwrite(sys.argv[2], shot)
    print(f"{sys.argv[2]}: photo and chart line {'found' if _has_photo_and_line(shot) else 'NOT found'}; "
          f"in colour {'yes' if _has_photo_and_line(shot, colour=True) else 'no'}")
