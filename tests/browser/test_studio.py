"""The studio page in a real headless Chromium (Debian's), driven by Playwright for Python.

The server runs as ``python -m prescribed studio --port 0`` in a subprocess
and is stopped with SIGTERM; the port must be free afterwards. The time from
a slider input to the redrawn plots is printed, not asserted.
``PRESCRIBED_STUDIO_SCREENSHOT=docs/studio.png`` also writes the screenshot there.
"""

import dataclasses
import json
import math
import os
import shutil
import socket
import statistics
import subprocess
import time
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from prescribed import cli
from prescribed.errors import ScenarioError
from prescribed.scenario import load_scenario, parse_scenario, read_document, shipped_scenarios
from prescribed.sim.simulate import step_count
from prescribed.studio.runs import MAX_POINTS
from tests.requirements import have, require
from tests.support.studio_process import running_studio

CHROMIUM = os.environ.get("PRESCRIBED_CHROMIUM", "/usr/bin/chromium")
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
FIRST_DRAW_TIMEOUT_MS = 300_000  # a fresh clone compiles the loop and the law first
REDRAW_TIMEOUT_MS = 60_000


@pytest.fixture(scope="module")
def server():
    with running_studio() as studio:
        assert len(studio.token) >= 32
        yield studio.url, studio.port, studio.address
        try:
            code, stopped = studio.terminate()
        except subprocess.TimeoutExpired:
            pytest.fail("the studio did not stop within 30 s of SIGTERM")
        assert code == 0, "".join(studio.lines)
        assert stopped < 2.0
        with pytest.raises(ConnectionRefusedError):  # nothing is left listening
            socket.create_connection(("127.0.0.1", studio.port), timeout=5).close()
        with socket.socket() as probe:  # and the port can be taken again (past TIME_WAIT)
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            probe.bind(("127.0.0.1", studio.port))


def require_chromium() -> None:
    """Require Playwright for Python and a Chromium at :data:`CHROMIUM`."""
    require(have("playwright"), 'Playwright for Python is not installed: pip install -e ".[test]"')
    require(
        Path(CHROMIUM).is_file() or shutil.which(CHROMIUM) is not None,
        f"no Chromium at {CHROMIUM} (Debian: apt-get install chromium)",
    )


@contextmanager
def chromium_tab(profile: Path) -> Iterator[tuple[Any, list[str]]]:
    """A tab of a headless Chromium with its profile in ``profile``, and the list its
    page errors and refusals by the page's Content-Security-Policy are appended to."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            str(profile),
            executable_path=CHROMIUM,
            headless=True,
            args=ARGS,
            viewport={"width": 1500, "height": 1000},
            accept_downloads=True,
        )
        try:
            tab = context.new_page()
            errors: list[str] = []
            tab.on("pageerror", lambda e: errors.append(str(e)))
            tab.on(
                "console",
                lambda m: (
                    errors.append(m.text)  # what the page's policy refused
                    if "Content Security Policy" in m.text
                    else None
                ),
            )
            yield tab, errors
        finally:
            context.close()


@pytest.fixture(scope="module")
def page(server, tmp_path_factory):
    require_chromium()
    with chromium_tab(tmp_path_factory.mktemp("chromium-profile")) as (tab, errors):
        tab.on(
            "request",
            lambda r: (
                errors.append(f"left the server: {r.url}")
                if not r.url.startswith((server[0], "data:", "blob:"))
                else None
            ),
        )
        assert tab.goto(server[0]).status == 403  # without the token: refused
        tab.goto(server[2])
        wait_until(tab, "window.studio && window.studio.drawnSeq > 0", FIRST_DRAW_TIMEOUT_MS)
        yield tab
    assert errors == []


def wait_until(tab, expression: str, timeout_ms: float) -> None:
    """Poll ``expression`` in the page (evaluated by the debugger, which the page's
    Content-Security-Policy, refusing ``eval``, leaves alone) until it is true."""
    deadline = time.monotonic() + timeout_ms / 1e3
    while not tab.evaluate(expression):
        if time.monotonic() > deadline:
            raise TimeoutError(f"not true within {timeout_ms / 1e3:g} s: {expression}")
        time.sleep(0.05)


def wait_redraw(tab, before: int) -> dict:
    """Wait until the page has drawn a request sent after ``before`` and is idle."""
    wait_until(
        tab,
        f"window.studio.drawnSeq > {before} && !window.studio.inFlight && "
        "window.studio.timer === null && !window.studio.pending",
        REDRAW_TIMEOUT_MS,
    )
    return tab.evaluate("window.studio.timing")


def page_metrics(tab, kind: str) -> dict:
    cells = tab.locator(f'#metrics tr[data-kind="{kind}"] td[data-metric]')
    return {
        cells.nth(i).get_attribute("data-metric"): json.loads(
            cells.nth(i).get_attribute("data-value")
        )
        for i in range(cells.count())
    }


def plotted(tab, plot: str, kind: str, axis) -> list:
    """The y values of ``kind``'s current curve (``axis``: its row or None) in the page's model
    of figure ``plot``, checked to be the very array its uPlot chart holds."""
    return tab.evaluate(f"""(() => {{
        const match = (s) => s.meta.kind === {json.dumps(kind)} && s.meta.pin === null &&
                             s.meta.axis === {json.dumps(axis)};
        const model = window.studio.plots[{json.dumps(plot)}].series.filter(match);
        const holder = window.studio.charts[{json.dumps(plot)}];
        const drawn = holder.fig.rows.flatMap((row, r) => row.series.flatMap((s, i) =>
            match(s) ? [holder.charts[r].data[i + 1]] : []));
        if (model.length !== 1 || drawn.length !== 1 || drawn[0] !== model[0].y) return null;
        return Array.from(model[0].y);
    }})()""")


def marks(tab, plot: str) -> dict:
    """The vertical lines (``x``) and horizontal lines (``y``) drawn on figure ``plot``, and
    the x range of its charts."""
    return tab.evaluate(f"""(() => {{
        const id = {json.dumps(plot)}, holder = window.studio.charts[id];
        const model = window.studio.plots[id].marks;
        return {{ ...model, drawn: holder.fig.marks === model,
                  x_ranges: holder.charts.map((u) => [u.scales.x.min, u.scales.x.max]) }};
    }})()""")


def python_run(ts: float, every: int | None = None):
    sc = load_scenario(shipped_scenarios()["paper-ts6-accel"])
    sc = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, ts=ts))
    method = sc.method if every is None else dataclasses.replace(sc.method, record_every=every)
    return sc, sc.simulate(method=method)


def test_moving_ts_redraws_what_python_computes(page):
    slider = page.locator('[data-field="controller.ts"] input[type=range]')
    before_metrics = page_metrics(page, "paper-ppt")
    timings = []
    for _ in range(6):  # one step each: 6.0 → 6.6 s
        seq = page.evaluate("window.studio.seq")
        slider.focus()
        page.keyboard.press("ArrowRight")
        timing = wait_redraw(page, seq)
        timings.append(timing["ms"])
        print({k: round(v) for k, v in timing.items()})
    ts = float(slider.input_value())
    assert (
        ts == pytest.approx(6.6)
        and float(page.locator('[data-field="controller.ts"] input[type=number]').input_value())
        == ts
    )
    sc, full = python_run(ts)
    every = math.ceil(step_count(sc.duration, sc.method.dt) / MAX_POINTS)
    _, decimated = python_run(ts, every)
    for axis in range(3):
        assert plotted(page, "plot-z1", "paper-ppt", axis) == decimated.error[0, :, axis].tolist()
    norm = np.max(np.abs(decimated.error[0]), axis=1).tolist()
    assert plotted(page, "plot-z1-log", "paper-ppt", None) == norm
    metrics = page_metrics(page, "paper-ppt")
    expected = json.loads(json.dumps(full.metrics_of(0)))
    assert metrics == {k: expected[k] for k in metrics}
    assert metrics["error_at_ts"] != before_metrics["error_at_ts"]
    for plot in ("plot-attitude", "plot-z1", "plot-z1-log", "plot-torque"):
        drawn = marks(page, plot)  # ts is marked where it now is, inside every row's x range
        assert drawn["drawn"] and [(m["at"], m["label"]) for m in drawn["x"]] == [(ts, "ts")]
        assert all(low <= ts <= high for low, high in drawn["x_ranges"])
    assert [m["at"] for m in marks(page, "plot-z1-log")["y"]] == [sc.tol]
    print(
        f"\nslider input → redraw (30 s scenario, 1 kHz, {len(norm)} points per curve): "
        f"median {statistics.median(timings):.0f} ms, max {max(timings):.0f} ms over "
        f"{len(timings)} moves: {', '.join(f'{t:.0f}' for t in timings)}"
    )


def test_a_broken_upload_shows_the_command_lines_line(page, tmp_path, monkeypatch, capsys):
    broken = tmp_path / "broken.toml"
    broken.write_text("duration = 30.0\n[plant\ninertia = [0.039, 0.039, 0.071]\n")
    with pytest.raises(ScenarioError) as info:
        read_document(broken)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["validate", "broken.toml"]) == 2
    line = capsys.readouterr().err.strip()
    assert line == f"prescribed: error: broken.toml: {info.value}"
    page.set_input_files("#upload", str(broken))
    slot = page.locator('[data-error-for="upload"]')
    slot.wait_for(state="visible", timeout=REDRAW_TIMEOUT_MS)
    assert slot.inner_text() == line.removeprefix("prescribed: error: ")
    # the page and the server go on: a bad field, then a good one
    eta1 = page.locator('[data-field="controller.eta1"] input[type=number]')
    seq = page.evaluate("window.studio.seq")
    eta1.fill("-1")
    field_error = page.locator('[data-error-for="controller.eta1"]')
    field_error.wait_for(state="visible", timeout=REDRAW_TIMEOUT_MS)
    assert field_error.inner_text() == "controller.eta1: must be finite and > 0, got -1.0"
    eta1.fill("1.76")
    wait_redraw(page, seq + 1)
    assert field_error.inner_text() == ""


def test_the_downloaded_toml_gives_the_pages_metrics(page, tmp_path):
    metrics = page_metrics(page, "paper-ppt")
    shown = float(page.locator('[data-field="controller.ts"] input[type=number]').input_value())
    with page.expect_download() as download:
        page.click("#download-toml")
    path = tmp_path / "scenario.toml"
    download.value.save_as(path)
    scenario = parse_scenario(tomllib.loads(path.read_text()))
    expected = json.loads(json.dumps(scenario.simulate().metrics_of(0)))
    assert metrics == {k: expected[k] for k in metrics}
    assert scenario.controller.ts == pytest.approx(shown)  # whatever the other tests moved


def test_pin_monte_carlo_and_screenshot(page, tmp_path):
    page.click("#pin")
    wait_until(
        page, "window.studio.plots['plot-z1'].series.some(s => s.meta.pin === 0)", REDRAW_TIMEOUT_MS
    )
    page.fill("#mc-runs", "20")
    page.click("#mc-run")
    wait_until(
        page, "window.studio.monteCarlo && window.studio.monteCarlo.runs === 20", REDRAW_TIMEOUT_MS
    )
    assert page.locator("#mc-result").inner_text().startswith("success 20 / 20")
    pinned = page.evaluate("""window.studio.plots['plot-z1'].series.filter(s => s.meta.axis === 0)
        .map(s => [s.meta.pin, s.name, Array.from(s.y)])""")
    assert [(p, name) for p, name, _ in pinned] == [(0, "pin 1 paper-ppt"), (None, "paper-ppt")]
    assert pinned[0][2] == pinned[1][2]  # the pinned run is the run it pinned
    errors = [e for e in page.evaluate("window.studio.monteCarlo.errors") if e and e > 0]
    bars = page.evaluate("window.studio.plots['plot-mc'].series[0]")
    width = bars["x"][1] - bars["x"][0]
    assert sum(bars["y"]) == len(errors) == 20
    for e in errors:  # each run's log10 error is in a bin, the first and last hold the extremes
        assert bars["x"][0] - width / 2 - 1e-9 <= math.log10(e) <= bars["x"][-1] + width / 2 + 1e-9
    assert bars["y"][0] > 0 and bars["y"][-1] > 0
    shot = tmp_path / "studio.png"
    page.screenshot(path=str(shot))
    assert shot.stat().st_size > 10_000
    target = os.environ.get("PRESCRIBED_STUDIO_SCREENSHOT")
    if target:
        shutil.copyfile(shot, target)
