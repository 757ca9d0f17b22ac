"""The report opens in headless Chromium with its images and tables and no console errors."""

from __future__ import annotations

import base64
import io
import shutil
import subprocess
from html.parser import HTMLParser

import pytest

CHROMIUM = next((shutil.which(n) for n in ("chromium", "chromium-browser") if shutil.which(n)), None)
pytestmark = [pytest.mark.browser, pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary installed")]


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images: list[str] = []
        self.tables = 0

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images.append(dict(attrs).get("src") or "")
        elif tag == "table":
            self.tables += 1


def _chromium(args, tmp_path):
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0", *args]  # fmt: skip
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def test_report_loads_in_chromium(quick_report, tmp_path):
    from PIL import Image

    url = (quick_report / "report.html").resolve().as_uri()
    proc = _chromium(["--dump-dom", url], tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    console = [line for line in proc.stderr.splitlines() if "CONSOLE" in line]
    assert not console, console
    dom = _Collect()
    dom.feed(proc.stdout)
    assert dom.tables >= 5
    assert len(dom.images) >= 7
    for src in dom.images:
        head, _, data = src.partition(",")
        assert head in ("data:image/png;base64", "data:image/gif;base64"), head[:40]
        with Image.open(io.BytesIO(base64.b64decode(data))) as im:  # a real, decodable image
            assert im.size[0] > 200 and im.size[1] > 200


def test_report_screenshot(quick_report, tmp_path):
    from PIL import Image

    shot = tmp_path / "shot.png"
    proc = _chromium(
        ["--window-size=1280,2000", f"--screenshot={shot}", (quick_report / "report.html").resolve().as_uri()], tmp_path
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    with Image.open(shot) as im:
        assert im.size == (1280, 2000)
        # not a blank page: the rendered report has many colours
        assert len(im.convert("RGB").getcolors(maxcolors=1 << 20) or []) > 50
