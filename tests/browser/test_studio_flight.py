"""A flight in the studio page, in headless Chromium (as tests/browser/test_studio.py):
the 3-D path is drawn on its canvas and dragging turns it; a position gain re-flies; the
downloaded TOML flies to the page's metrics.

The studio serves the shipped ``flight-circle-crazyflie.toml`` first.
"""

import json
import tomllib

import numpy as np
import pytest

from prescribed.scenario import parse_scenario, shipped_scenarios
from tests.browser.test_studio import (
    FIRST_DRAW_TIMEOUT_MS,
    chromium_tab,
    page_metrics,
    require_chromium,
    wait_redraw,
    wait_until,
)
from tests.support.studio_process import running_studio

SCENARIO = shipped_scenarios()["flight-circle-crazyflie"]
# Pixels of the path canvas that are not white, and a checksum of them all.
PIXELS = """(() => {
    const canvas = document.querySelector('#plot-path3d canvas');
    const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
    let inked = 0, sum = 0;
    for (let i = 0; i < data.length; i += 4) {
        if (data[i] !== 255 || data[i + 1] !== 255 || data[i + 2] !== 255) inked += 1;
        sum = (sum * 31 + data[i] + 7 * data[i + 1] + 13 * data[i + 2]) % 1000000007;
    }
    return { inked, sum, width: canvas.width, height: canvas.height };
})()"""


@pytest.fixture(scope="module")
def tab(tmp_path_factory):
    require_chromium()
    with (
        running_studio(str(SCENARIO)) as studio,
        chromium_tab(tmp_path_factory.mktemp("chromium-flight")) as (page, errors),
    ):
        page.goto(studio.address)
        wait_until(
            page,
            "window.studio && window.studio.drawnSeq > 0 && "
            "window.studio.last && window.studio.last.flight",
            FIRST_DRAW_TIMEOUT_MS,
        )
        yield page
    assert errors == []


def test_the_flight_is_drawn_in_3d_and_dragging_turns_it(tab):
    full = parse_scenario(tomllib.loads(SCENARIO.read_text())).simulate()
    assert page_metrics(tab, "se3-attitude") == json.loads(json.dumps(full.metrics))
    k = tab.evaluate("window.studio.last.runs[0].record_every")
    drawn = tab.evaluate("""window.studio.plots['plot-path3d'].series.map(
        (s) => [s.meta.what, s.x, s.y, s.z])""")
    assert [what for what, *_ in drawn] == ["position", "position_ref"]
    assert np.array_equal(np.array(drawn[0][1:]), full.position[::k].T)
    assert not tab.locator("#plot-position-error").is_hidden()
    assert tab.locator("#mc").is_hidden() and tab.locator("#plot-z1").is_hidden()
    before = tab.evaluate(PIXELS)
    assert before["inked"] > 0.01 * before["width"] * before["height"]  # not blank
    view = tab.evaluate("window.studio.view3d")
    box = tab.locator("#plot-path3d canvas").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    tab.mouse.move(x, y)
    tab.mouse.down()
    tab.mouse.move(x + 120, y + 40, steps=8)
    tab.mouse.up()
    turned = tab.evaluate("window.studio.view3d")
    # 0.01 rad per px dragged (a pixel's rounding either end aside)
    assert turned["azimuth"] == pytest.approx(view["azimuth"] + 1.2, abs=0.02)
    assert turned["elevation"] == pytest.approx(view["elevation"] + 0.4, abs=0.02)
    after = tab.evaluate(PIXELS)
    assert after["inked"] > 0.01 * after["width"] * after["height"]
    assert after["sum"] != before["sum"]  # the picture changed


def test_a_position_gain_reflies_and_the_download_reproduces_the_page(tab, tmp_path):
    before = page_metrics(tab, "se3-attitude")
    gain = tab.locator('[data-field="position.kp"] input[aria-label="kp[0]"]')
    original = gain.input_value()

    def set_gain(value: str) -> None:
        seq = tab.evaluate("window.studio.seq")
        gain.fill(value)
        gain.press("Tab")
        wait_redraw(tab, seq)

    set_gain("9")
    try:
        shown = page_metrics(tab, "se3-attitude")
        assert shown["position_rmse"] != before["position_rmse"]
        with tab.expect_download() as download:
            tab.click("#download-toml")
        path = tmp_path / "scenario.toml"
        download.value.save_as(path)
        scenario = parse_scenario(tomllib.loads(path.read_text()))
        assert scenario.position.kp[0] == 9.0
        assert shown == json.loads(json.dumps(scenario.simulate().metrics))
        assert not tab.locator('[data-error-for="position.kp"]').is_visible()
    finally:  # the page as the other tests of this module expect it, in any order
        set_gain(original)
    assert page_metrics(tab, "se3-attitude") == before
