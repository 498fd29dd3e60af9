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
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

import idiorust
from idiorust.runs.logfile import write_log
from idiorust.runs.logstore import LogDataset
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
    done = subprocess.run(
        command, capture_output=True, text=True, encoding="utf-8", timeout=120, check=False
    )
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


# -- hostile text: every user string that reaches the page stays text ------------------------

#: Markup that runs script if a page ever builds markup from its data, the placeholder the
#: page was once filled in through, a comment opener that breaks a <script> element, and the
#: line separators some parsers end a line at.
IMG = "<img src=x onerror=document.title='pwned'>"
DATA = "__DATA__</script><script>document.title='pwned'</script>"
COMMENT = "<!--<script>"
LINES = "a\u2028b\u2029c"

#: A Stage world (two rooms, no doors), imported under its file's name.
TWO_ROOMS = """\
define wall model ( color "black" )
wall ( pose [4 0.05 0 0] size [8 0.1 1] )
wall ( pose [4 3.95 0 0] size [8 0.1 1] )
wall ( pose [0.05 2 0 0] size [0.1 4 1] )
wall ( pose [7.95 2 0 0] size [0.1 4 1] )
wall ( pose [4 0.75 0 0] size [0.1 1.5 1] )
wall ( pose [4 3.25 0 0] size [0.1 1.5 1] )
position ( name "r0" pose [2 2 0 0] )
"""


class _Dom(HTMLParser):
    """The tags, the <html> attributes and the text of each element of a dumped DOM."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[str] = []
        self.root: dict[str, str | None] = {}
        self.text: dict[str, str] = {}
        self.cells: list[str] = []
        self._open: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append(tag)
        if tag == "html":
            self.root = dict(attrs)
        ident = dict(attrs).get("id")
        self._open.append(tag if ident is None else f"{tag}#{ident}")

    def handle_endtag(self, tag: str) -> None:
        if self._open:
            self._open.pop()

    def handle_data(self, data: str) -> None:
        if not self._open:
            return
        where = self._open[-1]
        self.text[where] = self.text.get(where, "") + data
        if where == "td":
            self.cells.append(data)


def _dom(browser: str, path: Path) -> _Dom:
    parsed = _Dom()
    parsed.feed(_chromium(browser, "--dump-dom", f"{path.as_uri()}#index=3").stdout)
    return parsed


def _check_inert(dom: _Dom, title: str, columns: list[str]) -> None:
    # The page's own script ran to its end, and drew row 3.
    assert dom.root.get("data-replay") == "ready", dom.root
    assert json.loads(dom.text["pre#probe"])["index"] == 3
    # The names are text, whole, where the page shows them; nothing of them became markup.
    assert dom.text["title"] == title
    assert dom.text["h3#title"] == title
    for name in columns:
        assert name in dom.cells, (name, dom.cells[:40])
    assert dom.tags.count("script") == 2, dom.tags
    assert "img" not in dom.tags


def test_hostile_names_stay_text(tmp_path: Path) -> None:
    """Every field that reaches the page, holding markup, the old placeholder, a comment
    opener or line separators: a Stage world's file name (the maze's name), a controller's
    string parameter and a paratope file name (a log dataset's identity), a log file's name,
    a maze's own name, the log's column names. The page runs its own script and no other."""
    browser = _browser()
    world = tmp_path / f"{IMG}.world"
    world.write_text(TWO_ROOMS, encoding="utf-8")
    stage = idiorust.Maze.load(world)
    assert stage.name == IMG
    result = idiorust.run(idiorust.RunSpec(stage, "ID", "D1", seed=1, log="full", t_max=20.0))
    assert result.log is not None
    columns = [IMG, DATA, COMMENT, LINES, "__proto__", "constructor"]
    log = {**dict(result.log), **{c: np.arange(len(result.log["t"]), dtype=float) for c in columns}}
    system = f'mypackage.control:Learner(label="{DATA}")'
    paratope = f"/data/{COMMENT}/{LINES}.toml"
    identity = {
        "key": f"k{LINES}",
        "world": IMG,
        "maze": str(world),
        "system": system,
        "paratope": paratope,
        "replicate": 0,
        "seed": 3,
    }
    LogDataset(tmp_path / "logs").write([(identity, log)])
    page = replay.cli_replay(tmp_path / "logs", tmp_path / "dataset.html")
    _check_inert(_dom(browser, page), f"{IMG} {system} {paratope} seed 3", columns)

    # A log file whose name holds markup (a file name has no "/"), replayed in a maze whose
    # own name holds all of it.
    m1_text = (Path(__file__).resolve().parent.parent / "mazes" / "m1.toml").read_text()
    maze_name = DATA + COMMENT + LINES + IMG
    hostile = m1_text.replace('name = "m1"', f"name = {json.dumps(maze_name)}")
    maze = idiorust.Maze.from_string(hostile, name="hostile.toml")
    assert maze.name == maze_name
    m1_run = idiorust.run(idiorust.RunSpec(maze, "R8", "D1", seed=2, log=True, t_max=20.0))
    assert m1_run.log is not None
    log_file = tmp_path / (maze_name.replace("/", "") + ".npz")
    write_log({k: v for k, v in m1_run.log.items() if v is not None}, log_file)
    page = replay.write_page(replay.load_replay(log_file, maze=maze), tmp_path / "file.html")
    _check_inert(_dom(browser, page), f"{maze_name}: {log_file.name}", [])
