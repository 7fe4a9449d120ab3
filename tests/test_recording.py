"""The Meshcat recording renders offline: headless Chromium shows the arm."""

import os

import matplotlib.image
import numpy as np
import pytest
from pydrake.geometry import Meshcat
from recording import ARM_ORANGE, color_pixels, find_chromium, screenshot

from drake_brake.errors import DrakeBrakeError
from drake_brake.runner import run
from drake_brake.scenario import load_scenario

# Skipped on a developer's machine without Chromium; in CI (.ci/run installs it) never.
needs_chromium = pytest.mark.skipif(
    find_chromium() is None and not os.environ.get("CI"),
    reason="headless Chromium not installed (Debian: apt-get install -y chromium)",
)


def test_color_pixels_counts_lit_and_shaded_orange(tmp_path):
    image = np.full((10, 20, 3), 0.8)  # grey background
    image[:2, :5] = ARM_ORANGE  # 10 lit pixels
    image[5:7, :5] = 0.5 * np.array(ARM_ORANGE)  # 10 shaded pixels
    image[8:, :] = (0.85, 0.1, 0.1)  # the obstacle's red: not orange
    png = tmp_path / "x.png"
    matplotlib.image.imsave(png, image)
    assert color_pixels(png) == 20


def test_screenshot_rejects_a_missing_file(tmp_path):
    with pytest.raises(DrakeBrakeError, match="no such HTML file"):
        screenshot(tmp_path / "none.html", tmp_path / "x.png")


@needs_chromium
def test_recording_shows_the_arm(tmp_path):
    scenario = load_scenario("sphere", override="braking_enabled: false\nduration: 0.5")
    result = run(scenario, meshcat=Meshcat())
    html = tmp_path / "recording.html"
    html.write_text(result.recording_html)
    shot = screenshot(html, tmp_path / "shot.png")
    assert color_pixels(shot) > 500
    # The check can fail: a page without the arm has no orange.
    blank = tmp_path / "blank.html"
    blank.write_text("<html><body style='background:#ccc'>no robot here</body></html>")
    assert color_pixels(screenshot(blank, tmp_path / "blank.png", budget_ms=500)) == 0
