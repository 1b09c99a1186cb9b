"""A real headless Chromium (Debian's chromium + chromium-driver, driven by Selenium) on the live page, fed by a
3-robot simulated run (`agritwin run --mirror` in its own process): the robots appear, move, rows turn to done,
and the twin's view of a robot shows when asked for.
Screenshots are kept in tests/artifacts/ (mirror_browser_running.png mid-run, mirror_browser.png at the end)."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .conftest import TOKEN
from .test_run_to_mirror import mirror_for, write_scenario

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts"
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--window-size=1400,1700")
MOVED_M = 0.5
TIMEOUT_S = 90.0
POLL_S = 0.1
# One round trip per poll: every robot's drawn position and every row's status.
READ_PAGE = """
return {
  conn: document.getElementById('conn').textContent,
  robots: Array.from(document.querySelectorAll('#map g.robot')).map(
      g => [g.dataset.robotId, parseFloat(g.dataset.x), parseFloat(g.dataset.y)]),
  rows: Array.from(document.querySelectorAll('#map polyline.row')).map(p => p.dataset.status),
  missed: document.getElementById('footer').dataset.missed,
  cards: document.querySelectorAll('.robot-card').length,
};
"""
# What a farmer reads: the row numbers on the map, each card's rows finished and what it is doing, and where
# the robots' ids and bodies sit on the screen.
READ_TEXTS = """
const box = (e) => { const b = e.getBoundingClientRect(); return [b.left, b.top, b.right, b.bottom]; };
return {
  rowNumbers: Array.from(document.querySelectorAll('#map .row-label')).map(t => t.textContent),
  finished: Object.fromEntries(Array.from(document.querySelectorAll('.robot-card')).map(
      c => [c.dataset.robotId, c.querySelector('.rows-done').textContent])),
  doing: Object.fromEntries(Array.from(document.querySelectorAll('.robot-card')).map(
      c => [c.dataset.robotId, c.querySelector('.mode').textContent])),
  labels: Array.from(document.querySelectorAll('#map .robot-label')).map(box),
  bodies: Array.from(document.querySelectorAll('#map .robot .body')).map(box),
  rowPitchPx: (() => { const r = Array.from(document.querySelectorAll('#map polyline.row')).map(
      p => p.getBoundingClientRect().top); return Math.abs(r[1] - r[0]); })(),
};
"""


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


@pytest.fixture
def chromium(tmp_path):
    if not (os.access(CHROMIUM, os.X_OK) and os.access(CHROMEDRIVER, os.X_OK)):
        pytest.skip(f"no headless browser: {CHROMIUM} and {CHROMEDRIVER} are needed "
                    "(apt-get install chromium chromium-driver)")
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (pip install selenium)")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in CHROMIUM_FLAGS + (f"--user-data-dir={tmp_path / 'chromium-profile'}",):
        options.add_argument(flag)
    # The driver is named explicitly, so Selenium Manager never looks for (or downloads) one.
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    yield driver
    driver.quit()


def test_the_page_shows_three_simulated_robots_moving_and_rows_turning_done(chromium, tmp_path):
    scenario = write_scenario(tmp_path)
    srv = mirror_for(scenario, twin=True)
    run = None
    try:
        chromium.get(f"{srv.url}?token={TOKEN}")
        deadline = time.monotonic() + TIMEOUT_S
        while chromium.execute_script(READ_PAGE)["conn"] != "live":
            assert time.monotonic() < deadline, "the page never went live"
            time.sleep(POLL_S)
        run = subprocess.Popen([sys.executable, "-m", "agritwin.cli", "run", str(scenario), "--mirror", srv.url,
                                "--token", TOKEN, "--quiet", "--out", str(tmp_path / "out")],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        first, moved, done_rows, page, working = {}, set(), 0, {}, None
        running_shot = ARTIFACTS / "mirror_browser_running.png"
        running_shot.unlink(missing_ok=True)
        while time.monotonic() < deadline:
            page = chromium.execute_script(READ_PAGE)
            for rid, x, y in page["robots"]:
                first.setdefault(rid, (x, y))
                if abs(x - first[rid][0]) + abs(y - first[rid][1]) > MOVED_M:
                    moved.add(rid)
            done_rows = page["rows"].count("done")
            if len(moved) == 3 and done_rows == 0 and not running_shot.exists():
                ARTIFACTS.mkdir(exist_ok=True)
                chromium.save_screenshot(str(running_shot))
                working = chromium.execute_script(READ_TEXTS)
            if run.poll() is not None and done_rows == 3:
                break
            time.sleep(POLL_S)
        time.sleep(0.5)  # the last batch and link refresh reach the page
        # The farmer asks for the twin's view of r2: the mirror renders it from r2's reported pose.
        chromium.find_element("css selector", '.robot-card[data-robot-id="r2"] .twin-btn').click()
        twin_width = 0
        while twin_width == 0 and time.monotonic() < deadline:
            time.sleep(POLL_S)
            twin_width = chromium.execute_script(
                "return document.querySelector('.robot-card[data-robot-id=\"r2\"] img.twin-img').naturalWidth")
        texts = chromium.execute_script(READ_TEXTS)
        ARTIFACTS.mkdir(exist_ok=True)
        shot = ARTIFACTS / "mirror_browser.png"
        chromium.save_screenshot(str(shot))
        print(f"screenshot: {shot}")
        output = run.communicate(timeout=TIMEOUT_S)[0]
        assert run.returncode == 0, output
        assert sorted(first) == ["r1", "r2", "r3"] and page["cards"] == 3
        assert moved == {"r1", "r2", "r3"}, f"robots seen moving: {sorted(moved)}"
        assert page["rows"] == ["done", "waiting"] * 3
        assert page["missed"] == "0"
        assert "0 dropped" in output
        assert twin_width == 400 and srv.twin.rendered >= 1
        # Rows are numbered from 1 on the map and on the cards alike (row id 0 is row 1).
        assert texts["rowNumbers"] == ["1", "2", "3", "4", "5", "6"]
        assert texts["finished"] == {"r1": "rows finished: 1 of 1 (row 1)", "r2": "rows finished: 1 of 1 (row 3)",
                                     "r3": "rows finished: 1 of 1 (row 5)"}
        assert working is not None, "no moment with the three robots moving and no row done yet"
        assert [working["doing"][r].split(" · ")[0] for r in ("r1", "r2", "r3")] == \
            ["working row 1", "working row 3", "working row 5"]
        # To scale on this small field: a robot (0.8 m long, 0.83 m wide) is narrower than two row spacings,
        # so it never hides the next row; no robot's id covers another's.
        for body in texts["bodies"]:
            assert body[3] - body[1] < 2 * texts["rowPitchPx"]
        labels = texts["labels"]
        assert not any(_overlap(a, b) for i, a in enumerate(labels) for b in labels[i + 1:])
    finally:
        if run is not None and run.poll() is None:
            run.kill()
            run.communicate()
        srv.close()
