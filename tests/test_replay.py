"""The offline Meshcat replay: written by `oopdrake run --record`, and it renders in Chromium."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess

import numpy as np
import pytest
from PIL import Image

from oopdrake.cli import main
from oopdrake.replay import TIME_SCALE


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay")
    html = out / "bag.html"
    # The default 10 × 13 bag: one opaque column per panel (130 meshes; it had a face and a
    # translucent column each, 260 meshes, whose page hung headless Chromium in 5 of 20
    # starts beside a running batch, against 3 of 20 now and 0 of 10 for a blank page).
    code = main(["run", "scenarios/free_deployment.yaml", "--out", str(out / "run"),
                 "--record", str(html), "--set", "duration_s=0.03"])
    assert code == 0
    return html


def test_record_writes_a_self_contained_animation(replay):
    text = replay.read_text(encoding="utf-8")
    assert "set_animation" in text or "animations" in text
    assert f"timeScale={TIME_SCALE}" in text
    assert len(text) > 100_000  # the meshcat viewer and the recorded scene are inlined
    assert "http://" not in text.split("<script")[0]  # no external resources in the head


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


#: Headless Chromium sometimes hangs at start-up, whatever the flags: between 1 start in 10
#: and 1 in 3 on a quiet 2-core machine (measured: 1 of 8 starts, 2 to 6 of 20 per flag set
#: tried, 3 of 9 test runs). A render takes about 2 s, so each start gets its own time limit
#: and a fresh profile; six starts all hanging is then at worst 1 in 700.
CHROMIUM_STARTS = 6
CHROMIUM_START_TIMEOUT_S = 30


def _screenshot(browser: str, url: str, shot, profile_root) -> None:
    """Render ``url`` to ``shot`` in headless Chromium; a start that hangs is killed with its
    child processes and started again."""
    for start in range(CHROMIUM_STARTS):
        proc = subprocess.Popen(
            [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={profile_root / f'profile{start}'}",
             "--enable-unsafe-swiftshader", "--use-angle=swiftshader", "--window-size=800,600",
             "--virtual-time-budget=1500", f"--screenshot={shot}", url],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            code = proc.wait(timeout=CHROMIUM_START_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):  # it may end just now
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            continue
        assert code == 0, f"chromium exited with {code}"
        return
    pytest.fail(f"headless chromium hung {CHROMIUM_STARTS} times")


def test_replay_renders_in_headless_chromium(replay, tmp_path):
    browser = _chromium()
    if browser is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed: .ci/run must install Debian's chromium")
        pytest.skip("chromium not installed (apt-get install chromium)")
    shot = tmp_path / "shot.png"
    _screenshot(browser, replay.as_uri(), shot, tmp_path)
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=float)
    assert pixels.std() > 5.0  # not a blank page
    # The bag's fabric colour (near-white, slightly warm) is on screen.
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    fabric = (r > 190) & (g > 190) & (b > 170) & (r - b >= 3)
    assert fabric.sum() > 200
