"""The replay page in a real headless browser (the system's Chromium): loaded from the file
system, scrubbed, stepped and played; what it draws and shows is compared with the log, and
a screenshot is kept as the test's artefact.

The page reads ``#index=K&step=S&play=1`` from its address and writes what it drew (the
row, the robot's canvas position, the canvas pixel there, the antibody shown) into
``<pre id="probe">``; ``chromium --dump-dom`` prints the document after the page's scripts
ran (``--virtual-time-budget`` lets its timers fire without waiting in real time)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

import idiorust
from idiorust.viz import replay

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
ROBOT_RGB = replay._COLOURS["robot"]


def _browser() -> str:
    for name in BROWSERS:
        found = shutil.which(name)
        if found:
            return found
    reason = f"no headless browser found ({', '.join(BROWSERS)}): `make browser` installs one"
    if os.environ.get("IDIORUST_REQUIRE_OPTIONAL"):
        pytest.fail(reason)
    pytest.skip(reason)


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any], replay.Replay]:
    maze = idiorust.Maze.load("m1")
    result = idiorust.run(idiorust.RunSpec(maze, "ID", "D1", seed=1, log="full", t_max=120.0))
    assert result.log is not None
    log = dict(result.log)
    r = replay.load_replay(log, maze="m1")
    out = replay.write_page(r, tmp_path_factory.mktemp("page") / "replay.html")
    return out, log, r


def _chromium(browser: str, *args: str) -> subprocess.CompletedProcess[str]:
    command = [
        browser,
        "--headless",
        "--no-sandbox",  # CI runs as root, where Chromium's sandbox cannot start
        "--disable-gpu",
        "--no-first-run",
        "--hide-scrollbars",
        "--virtual-time-budget=3000",
        "--window-size=1200,900",  # one layout for the probes and the screenshot
        *args,
    ]
    done = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return done


def _probe(browser: str, path: Path, fragment: str) -> dict[str, Any]:
    dom = _chromium(browser, "--dump-dom", f"{path.as_uri()}#{fragment}").stdout
    start = dom.index('<pre id="probe">') + len('<pre id="probe">')
    probe: dict[str, Any] = json.loads(dom[start : dom.index("</pre>", start)])
    return probe


def _expected_position(r: replay.Replay, i: int) -> tuple[float, float]:
    scale, xmin, ymax, _ = replay.canvas_transform(r.geometry, 640)
    x, y, _ = r.pose()
    return (x[i] - xmin) * scale, (ymax - y[i]) * scale


def test_page_scrubs_steps_and_draws_the_log(
    page: tuple[Path, dict[str, Any], replay.Replay],
) -> None:
    browser = _browser()
    path, log, r = page
    for i in (0, 37, r.n // 2, r.n - 1):
        probe = _probe(browser, path, f"index={i}")
        assert probe["index"] == i
        assert probe["antibody"] == str(int(log["executed"][i]))
        np.testing.assert_allclose(probe["robot"], _expected_position(r, i), atol=1e-9)
        assert probe["pixel"][:3] == list(ROBOT_RGB), probe  # the footprint is drawn there
    stepped = _probe(browser, path, "index=10&step=5")
    assert stepped["index"] == 15
    assert stepped["antibody"] == str(int(log["executed"][15]))
    # Past the end, stepping stays on the last row.
    assert _probe(browser, path, f"index={r.n - 2}&step=4")["index"] == r.n - 1


def test_page_plays(page: tuple[Path, dict[str, Any], replay.Replay]) -> None:
    browser = _browser()
    path, log, _ = page
    probe = _probe(browser, path, "index=0&play=1")
    # 3 s of virtual time at 20x: the timeline moved on (to the end of this short run or on
    # the way there), and what is shown is the row it reached.
    assert probe["index"] > 0
    assert probe["antibody"] == str(int(log["executed"][probe["index"]]))


def test_page_screenshot(page: tuple[Path, dict[str, Any], replay.Replay], tmp_path: Path) -> None:
    """The screenshot (kept in the test's tmp dir) shows the robot where the log puts it."""
    browser = _browser()
    path, _, r = page
    i = r.n // 2
    shot = tmp_path / "replay-page.png"
    _chromium(browser, f"--screenshot={shot}", f"{path.as_uri()}#index={i}")
    print(f"replay page screenshot: {shot}")
    probe = _probe(browser, path, f"index={i}")
    left, top = probe["canvas"]
    with Image.open(shot) as image:
        pixels = np.asarray(image.convert("RGB"))
    canvas = pixels[int(top) : int(top) + 460, int(left) : int(left) + 642]
    ys, xs = np.nonzero(np.all(canvas == ROBOT_RGB, axis=-1))
    assert xs.size > 20, "no robot drawn in the screenshot's maze canvas"
    ex, ey = _expected_position(r, i)
    # The footprint's centre is 0.04 m behind the centre of rotation: a few pixels at most.
    assert abs(xs.mean() - 1 - ex) < 4 and abs(ys.mean() - 1 - ey) < 4, (xs.mean(), ys.mean())
