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


def test_web_viewer_shows_photo_and_chart_line(tmp_path):
    _need_browser()
    from playwright.sync_api import sync_playwright

    rec = tmp_path / "demo.rrd"
    p = subprocess.run([sys.executable, "-m", "shoreviz", "demo", "--recording", str(rec)], capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert rec.is_file()
    web, grpc = _free_port(), _free_port()
    rerun = [sys.executable, "-m", "rerun"]
    server = subprocess.Popen(rerun + ["--serve-web", "--web-viewer-port", str(web), "--port", str(grpc), str(rec)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        _wait_port(web)
        from shoreviz.recording import web_url

        url = web_url(web, grpc)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=[
                "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-sandbox",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--no-first-run", "--disable-quic"])
            page = browser.new_page(viewport={"width": 1600, "height": 1000})
            page.goto(url)
            shot = None
            cdp = page.context.new_cdp_session(page)
            deadline = time.time() + 150
            while time.time() < deadline:
                time.sleep(10)
                data = base64.b64decode(cdp.send("Page.captureScreenshot", {"format": "png"})["data"])
                shot = _decode(data)
                if _has_photo_and_line(shot):
                    break
            browser.close()
        out = Path(os.environ.get("SHOREVIZ_SCREENSHOT", tmp_path / "viewer.png"))
        import cv2

        cv2.imwrite(str(out), shot)
        assert _has_photo_and_line(shot), f"viewer screenshot lacks the photo or the chart line: {out}"
    finally:
        import signal

        os.killpg(server.pid, signal.SIGTERM)  # python -m rerun runs the viewer binary as a child
        server.wait(10)


def _decode(png: bytes):
    import cv2

    return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)


def _has_photo_and_line(bgr) -> bool:
    """The photo (many mid-grey pixels in one block) and the best chart line (cyan, 0,200,255 RGB)."""
    if bgr is None:
        return False
    b, g, r = (bgr[..., i].astype(int) for i in range(3))
    grey = (abs(r - g) < 6) & (abs(g - b) < 6) & (r > 35) & (r < 225)
    cyan = (r < 80) & (g > 150) & (g < 240) & (b > 200)
    rows = np.flatnonzero(grey.sum(axis=1) > 150)  # wide runs of grey: the photo, not UI text
    return len(rows) > 150 and int(cyan.sum()) > 300
