"""The page in a real browser: draw, train, watch the path and the curve, reload, reopen.

Driven by Playwright with Debian's Chromium (``/usr/bin/chromium``; never a downloaded browser).
Skipped when either is missing. Screenshots go to ``test-artifacts/`` at the repository root.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

pytest.importorskip("fastapi")
uvicorn = pytest.importorskip("uvicorn")
sync_api = pytest.importorskip("playwright.sync_api")

from qpath.web.app import create_app  # noqa: E402

from .conftest import serve_in_thread  # noqa: E402

CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = Path(__file__).resolve().parents[1] / "test-artifacts"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]

if not CHROMIUM.exists():
    pytest.skip(f"{CHROMIUM} is not installed (apt-get install chromium)", allow_module_level=True)


@pytest.fixture(scope="module")
def server_url(tmp_path_factory):
    """The app under uvicorn on a free loopback port, in a thread of this process."""
    db = tmp_path_factory.mktemp("browser") / "page.db"
    app = create_app(db, max_concurrent=2, run_time_limit=30, max_side=512)
    with serve_in_thread(app) as url:
        yield url


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield launched
        launched.close()


@pytest.fixture
def page(browser, server_url):
    context = browser.new_context(viewport={"width": 1440, "height": 960})
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    # the page must load nothing from elsewhere
    outside: list[str] = []
    page.on(
        "request",
        lambda r: outside.append(r.url) if not r.url.startswith((server_url, "blob:")) else None,
    )
    page.goto(server_url + "/")
    page.wait_for_function("() => state.info !== null")
    yield page
    context.close()
    assert not errors, errors
    assert not outside, outside


def shot(page, name: str) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=True)


class MapCanvas:
    """Pointer gestures on the map canvas, in cells."""

    def __init__(self, page, height: int, width: int) -> None:
        self.page = page
        self.box = page.locator("#map").bounding_box()
        self.height, self.width = height, width

    def at(self, row: int, col: int) -> tuple[float, float]:
        return (
            self.box["x"] + (col + 0.5) * self.box["width"] / self.width,
            self.box["y"] + (row + 0.5) * self.box["height"] / self.height,
        )

    def drag(self, start: tuple[int, int], end: tuple[int, int]) -> None:
        self.page.mouse.move(*self.at(*start))
        self.page.mouse.down()
        self.page.mouse.move(*self.at(*end), steps=10)
        self.page.mouse.up()

    def click(self, row: int, col: int) -> None:
        self.page.mouse.click(*self.at(row, col))

    def stroke(self, *cells: tuple[int, int]) -> None:
        """Press on the first cell, drag through the others in straight lines, release."""
        self.page.mouse.move(*self.at(*cells[0]))
        self.page.mouse.down()
        for cell in cells[1:]:
            self.page.mouse.move(*self.at(*cell), steps=12)
        self.page.mouse.up()


def curve_pixels(page, selector: str) -> int:
    """How many pixels of the chart have the curve's blue."""
    return page.evaluate(
        """(sel) => {
            const c = document.querySelector(sel);
            const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
            let n = 0;
            for (let i = 0; i < d.length; i += 4) {
                if (Math.abs(d[i] - 63) < 40 && Math.abs(d[i + 1] - 119) < 40
                    && Math.abs(d[i + 2] - 192) < 40 && d[i + 3] > 100) n++;
            }
            return n;
        }""",
        selector,
    )


def train_until_done(page, drawn: str = "() => state.overlay.learned !== null") -> int:
    """Press Train, wait until the run is done and ``drawn`` holds; return the run's id."""
    page.click("#train")
    page.wait_for_selector("#run-status.done", timeout=60_000)
    page.wait_for_function(drawn)
    return page.evaluate("() => state.runId")


def colour_pixels(page, rgb: tuple[int, int, int]) -> int:
    """How many pixels of the map canvas have (nearly) the colour ``rgb``."""
    return page.evaluate(
        """([r, g, b]) => {
            const c = document.getElementById("map");
            const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
            let n = 0;
            for (let i = 0; i < d.length; i += 4) {
                if (Math.abs(d[i] - r) < 25 && Math.abs(d[i + 1] - g) < 25
                    && Math.abs(d[i + 2] - b) < 25) n++;
            }
            return n;
        }""",
        list(rgb),
    )


def test_draw_train_see_path_and_curve_then_reload_and_reopen(page, server_url):
    page.fill("#rows", "8")
    page.fill("#cols", "10")
    page.click("#resize")
    canvas = MapCanvas(page, 8, 10)
    canvas.drag((1, 4), (6, 4))  # a wall across the straight line
    canvas.drag((6, 5), (6, 7))
    page.click('label.tool:has(input[value="start"])')
    canvas.click(4, 1)
    page.click('label.tool:has(input[value="goal"])')
    canvas.click(3, 8)
    drawn = page.evaluate("() => ({rows: rows(), start: state.start, goal: state.goal})")
    assert drawn["start"] == [4, 1] and drawn["goal"] == [3, 8]
    assert [row[4] for row in drawn["rows"][1:7]] == ["#"] * 6
    assert drawn["rows"][6][5:8] == "###"
    shot(page, "web-1-drawn")

    page.select_option("#learner", "q")
    page.fill("#seed", "2")
    run_id = train_until_done(page, "() => charts.curve !== null && state.overlay.learned !== null")

    verdict = page.locator("#verdict")
    assert "optimal" in verdict.inner_text()
    learned = page.evaluate("() => state.overlay.learned")
    assert learned[0] == [4, 1] and learned[-1] == [3, 8]
    assert all(drawn["rows"][r][c] == "." for r, c in learned)
    assert page.locator("#stat-cost").inner_text() == page.locator("#stat-optimal").inner_text()
    assert curve_pixels(page, "#chart-episodes") > 20
    assert curve_pixels(page, "#chart-time") > 5
    green = page.evaluate(
        """() => {
            const c = document.getElementById("map");
            const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
            let n = 0;
            for (let i = 0; i < d.length; i += 4) if (d[i] < 60 && d[i+1] > 120 && d[i+2] < 90) n++;
            return n;
        }"""
    )
    assert green > 100, "the learned path is drawn in green"
    labels = page.locator("#downloads a").all_inner_texts()
    assert {"policy .npz", "map figure .png", "reward figure .png"} <= set(labels)
    shot(page, "web-2-trained")

    page.reload()
    page.wait_for_function("() => state.info !== null")
    row = page.locator(f'#runs tr[data-id="{run_id}"]')
    row.wait_for()
    assert "done" in row.inner_text()
    # the hash reopens the run by itself; opening it from the list works as well
    page.evaluate("() => { state.runId = null; resetRunCard(null); clearOverlay(); }")
    row.locator("button.open").click()
    page.wait_for_selector("#run-status.done")
    page.wait_for_function("() => state.overlay.learned !== null && charts.curve !== null")
    assert page.evaluate("() => state.overlay.learned") == learned
    assert page.evaluate("() => rows()") == drawn["rows"]
    shot(page, "web-3-reopened")


def test_generate_upload_save_and_cancel(page, server_url, tmp_path):
    page.fill("#rows", "64")
    page.fill("#cols", "64")
    page.click("#resize")
    page.select_option("#gen-kind", "maze")
    page.fill("#gen-seed", "5")
    page.click("#generate")
    page.wait_for_function("() => state.height === 64 && state.blocked.some((v) => v === 1)")

    # a pure random walk never converges: cancel it while it runs
    page.select_option("#learner", "q")
    page.select_option("#exploration", "epsilon")
    page.fill("#epsilon", "1")
    page.select_option("#init", "zero")
    page.click("#train")
    page.wait_for_selector("#run-status.running", timeout=30_000)
    page.wait_for_function(
        "() => Number(document.getElementById('stat-episodes').textContent.replace(/,/g, '')) > 0"
    )
    shot(page, "web-4-running")
    page.click("#cancel")
    page.wait_for_selector("#run-status.cancelled", timeout=10_000)

    movingai = tmp_path / "corridor.map"
    movingai.write_text("type octile\nheight 4\nwidth 6\nmap\n......\n.@@@@.\n.T..W.\n......\n")
    page.set_input_files("#upload", str(movingai))
    page.wait_for_function("() => state.height === 4 && state.width === 6")
    assert page.evaluate("() => rows()") == ["......", ".####.", ".#..#.", "......"]
    assert "swamp" in page.locator("#notice").inner_text()

    page.fill("#map-name", "corridor")
    page.click("#save-map")
    page.locator("#maps tr", has_text="corridor").wait_for()
    shot(page, "web-5-saved-map")


def test_a_512_by_512_map_is_drawn_on_one_canvas(page):
    page.fill("#rows", "512")
    page.fill("#cols", "512")
    page.click("#resize")
    page.select_option("#gen-kind", "random")
    page.click("#generate")
    page.wait_for_function("() => state.height === 512 && state.width === 512")
    assert page.locator("canvas#map").count() == 1
    assert page.locator("#canvas-wrap *").count() == 1  # no DOM element per cell
    began = time.monotonic()
    MapCanvas(page, 512, 512).drag((10, 10), (200, 300))
    assert time.monotonic() - began < 5
    assert page.evaluate("() => state.blocked.length") == 512 * 512
    train_until_done(page)
    shot(page, "web-6-512")


DEMO_PURPLE = (94, 60, 153)  # COLORS.demo in canvas.js


def test_draw_a_demonstration_train_with_it_and_see_it_again_after_a_reload(page):
    page.fill("#rows", "8")
    page.fill("#cols", "10")
    page.click("#resize")
    canvas = MapCanvas(page, 8, 10)
    canvas.drag((1, 4), (6, 4))  # a wall across the straight line, start (7,0), goal (0,9)
    page.click('label.tool:has(input[value="demo"])')
    assert "drag through neighbouring cells" in page.locator("#tool-hint").inner_text()
    message = page.locator("#demo-message")

    canvas.click(3, 3)  # not the start
    assert "begins at the start (7,0)" in message.inner_text()
    canvas.click(7, 0)
    canvas.click(5, 2)  # two cells away
    assert "(7,0) → (5,2) is not a legal move: the cells are not neighbours" in message.inner_text()
    canvas.stroke((7, 0), (7, 3), (6, 3), (5, 3))
    canvas.click(5, 4)  # the wall
    assert "(5,3) → (5,4) is not a legal move: (5,4) is blocked" in message.inner_text()
    assert page.evaluate("() => state.demo.length") == 6
    page.click("#clear-demo")
    assert page.evaluate("() => state.demo") == []
    assert page.locator("#clear-demo").is_disabled()

    # a detour round the top of the wall: 7 moves up, 9 across
    detour = ((7, 0), (0, 0), (0, 9))
    canvas.stroke(*detour)
    expected = [[r, 0] for r in range(7, -1, -1)] + [[0, c] for c in range(1, 10)]
    assert page.evaluate("() => state.demo") == expected
    assert message.is_hidden()
    assert "16 moves, start to goal" in page.locator("#demo-status").inner_text()

    # editing the map under the demonstration clears it, with a message
    page.click('label.tool:has(input[value="obstacle"])')
    canvas.click(0, 5)
    assert page.evaluate("() => state.demo") == []
    assert "cleared: (0,5) on it is now an obstacle" in message.inner_text()
    canvas.click(0, 5)  # a stroke that starts on an obstacle erases it
    page.click('label.tool:has(input[value="demo"])')
    canvas.stroke(*detour)
    page.click('label.tool:has(input[value="goal"])')
    canvas.click(1, 9)
    assert page.evaluate("() => state.demo") == []
    assert "Moving the goal cleared the demonstration" in message.inner_text()
    canvas.click(0, 9)
    page.click('label.tool:has(input[value="demo"])')
    canvas.stroke(*detour)
    assert page.evaluate("() => state.demo") == expected

    page.select_option("#learner", "q")
    page.select_option("#init", "random")
    page.fill("#seed", "1")
    run_id = train_until_done(page)
    assert "optimal" in page.locator("#verdict").inner_text()
    assert page.locator("#stat-cost").inner_text() == page.locator("#stat-optimal").inner_text()
    shown = page.locator("#run-demos").inner_text()
    assert "Demonstration: 16 moves, cost 16" in shown and "% above the optimum" in shown
    learned = page.evaluate("() => state.overlay.learned")
    assert learned != expected and learned[0] == [7, 0] and learned[-1] == [0, 9]
    assert colour_pixels(page, DEMO_PURPLE) > 300, "the demonstration is drawn in purple"
    shot(page, "web-7-demonstration")

    page.reload()  # the hash reopens the run, with the demonstration it was shown
    page.wait_for_function("() => state.info !== null")
    page.wait_for_selector("#run-status.done")
    page.wait_for_function("() => state.overlay.learned !== null && state.demo.length > 0")
    assert page.evaluate("() => state.runId") == run_id
    assert page.evaluate("() => state.demo") == expected
    assert "16 moves" in page.locator("#run-demos").inner_text()
    assert colour_pixels(page, DEMO_PURPLE) > 300
    shot(page, "web-8-demonstration-reopened")
