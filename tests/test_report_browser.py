"""Headless Chromium opens the generated report.html from disk: every image loads and a
screenshot is not blank.

Chromium is Debian's ``chromium`` package (``tests/support/ensure_chromium.sh`` installs it).
Without it the test is skipped -- except under ``CI=true``, where it fails.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess

import numpy as np
import pytest

from support.studies import reference_run

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--hide-scrollbars", "--mute-audio"]

#: appended to a copy of the report: records, after load, how many images decoded
PROBE = ("<script>window.addEventListener('load',function(){var im=Array.from(document.images);"
         "var ok=im.filter(function(i){return i.complete&&i.naturalWidth>0&&i.naturalHeight>0;})"
         ".length;var d=document.createElement('pre');d.id='geardyn-probe';d.textContent="
         "'GEARDYN-IMAGES '+im.length+' LOADED '+ok+' END';document.body.appendChild(d);});"
         "</script>")


def _chromium():
    for exe in ("chromium", "chromium-browser"):
        path = shutil.which(exe)
        if path:
            return path
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail("chromium is not installed (run tests/support/ensure_chromium.sh)")
    pytest.skip("chromium is not installed (tests/support/ensure_chromium.sh installs it)")


def _run(exe, tmp_path, *args, timeout=120):
    profile = tmp_path / "chromium-profile"
    profile.mkdir(exist_ok=True)
    return subprocess.run([exe, *FLAGS, f"--user-data-dir={profile}", *args],
                          capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "HOME": str(tmp_path)})


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    return reference_run(tmp_path_factory) / "report.html"


def test_report_is_self_contained(report):
    text = report.read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//|file:)""", text)
    assert "@import" not in text and "url(http" not in text
    imgs = re.findall(r'<img [^>]*src="data:image/png;base64,', text)
    assert len(imgs) >= 8


def test_chromium_loads_every_image(report, tmp_path):
    exe = _chromium()
    probe = tmp_path / "report_probe.html"
    text = report.read_text()
    n_img = text.count("<img ")
    probe.write_text(text.replace("</body>", PROBE + "</body>"))
    p = _run(exe, tmp_path, "--virtual-time-budget=15000", "--dump-dom", probe.as_uri())
    m = re.search(r"GEARDYN-IMAGES (\d+) LOADED (\d+) END", p.stdout)
    assert m, (p.returncode, p.stderr[-2000:])
    total, loaded = int(m.group(1)), int(m.group(2))
    assert total == n_img > 0
    assert loaded == total, f"{total - loaded} of {total} images did not load"


def test_chromium_screenshot_is_not_blank(report, tmp_path):
    exe = _chromium()
    shot = tmp_path / "shot.png"
    p = _run(exe, tmp_path, f"--screenshot={shot}", "--window-size=1280,2400",
             report.as_uri())
    assert shot.exists() and shot.stat().st_size > 10_000, (p.returncode, p.stderr[-2000:])
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)[..., :3]
    assert img.shape[0] >= 2000 and img.shape[1] >= 1200
    assert float(img.std()) > 0.05
    colours = np.unique((img.reshape(-1, 3) * 255).astype(np.uint8), axis=0)
    assert len(colours) > 50  # text, tables, navigation, not a flat page
    # the page is mostly white but not all of it
    white = np.mean(np.all(img.reshape(-1, 3) > 0.97, axis=1))
    assert 0.3 < white < 0.995
