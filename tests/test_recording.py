"""The Meshcat recording renders offline: headless Chromium shows the arm."""

import json
import os

import matplotlib.image
import numpy as np
import pytest
from pydrake.geometry import Meshcat
from recording import (
    ARM_ORANGE,
    NO_ANIMATION,
    PLAYBACK,
    SEEK,
    chroma_pixels,
    color_mask,
    color_pixels,
    find_chromium,
    overlap,
    page_title,
    screenshot,
)

from drake_brake.diagram import make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.runner import run
from drake_brake.scenario import load_scenario
from drake_brake.systems.prediction_visualizer import GHOST_ARMED, GHOST_FIRED

ARMED = (GHOST_ARMED.r(), GHOST_ARMED.g(), GHOST_ARMED.b())
FIRED = (GHOST_FIRED.r(), GHOST_FIRED.g(), GHOST_FIRED.b())
THREE_LOOP_ONCE = 2200  # three.js' LoopOnce
# Once the animation is at time t, the overlay's text as the page's title.
HUD_TEXT = """
(function hud() {
  const a = viewer.animator;
  if (a.actions.length == 0 || Math.abs(a.time - %(t)r) > 1e-9) { setTimeout(hud, 5); return; }
  requestAnimationFrame(() => requestAnimationFrame(() => {
    document.title = document.getElementById("drake-brake-hud").textContent; }));
})();
"""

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


@pytest.mark.slow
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


def zero_pose_page(scenario, path):
    """The scene with the arm at the model's zero pose (the plant's default positions), seen
    from the scenario's camera: what a recording must not open on."""
    meshcat = Meshcat()
    diagram, h = make_diagram(scenario, meshcat=meshcat)
    view = scenario.visualization
    meshcat.SetCameraPose(np.asarray(view.camera, float), np.asarray(view.target, float))
    context = diagram.CreateDefaultContext()
    h.visualizer.ForcedPublish(h.visualizer.GetMyContextFromRoot(context))
    path.write_text(meshcat.StaticHtml())
    return path


@pytest.mark.slow
@needs_chromium
def test_a_recording_opens_on_the_first_frame_and_plays_once(tmp_path):
    scenario = load_scenario("sphere", override="braking_enabled: false\nduration: 2.0")
    html = tmp_path / "recording.html"
    html.write_text(run(scenario, meshcat=Meshcat()).recording_html)

    def arm(name, page=html, **options):
        return color_mask(screenshot(page, tmp_path / f"{name}.png", **options))

    first, last = arm("first", seek=0.0), arm("last", seek=2.0)
    zero = arm("zero", zero_pose_page(scenario, tmp_path / "zero.html"))
    # The poses differ in the pictures: the checks below can fail.
    assert overlap(first, last) < 0.5 and overlap(first, zero) < 0.5
    # The scene the page holds before its animation (what a browser that does not play it
    # shows), and the page just opened: the run's first frame.
    assert overlap(arm("static", script=NO_ANIMATION), first) > 0.9
    # Left alone, it plays once and stays on the last frame.
    assert overlap(arm("ended", budget_ms=10000), last) > 0.9
    playback = json.loads(page_title(html, PLAYBACK))
    assert playback["playing"] and playback["duration"] == pytest.approx(2.0, abs=0.02)
    # The animation plays from the first frame: loaded, it is at its start.
    assert playback["time"] < 0.05, playback
    assert set(playback["loop"]) == {THREE_LOOP_ONCE} and set(playback["repetitions"]) == {1}
    assert all(playback["clamp"])
    # Unbraked: no prediction, no ghost.
    assert chroma_pixels(tmp_path / "first.png", ARMED) == 0


@pytest.mark.slow
@needs_chromium
def test_the_sphere_recording_shows_the_ghost_and_its_colour_on_firing(tmp_path):
    result = run(load_scenario("sphere"), meshcat=Meshcat())
    assert result.trigger_time is not None
    size = result.summary["recording_bytes"]
    assert size == len(result.recording_html.encode()) and size < 10e6
    html = tmp_path / "recording.html"
    html.write_text(result.recording_html)
    before = screenshot(html, tmp_path / "before.png", seek=result.trigger_time - 0.02)
    after = screenshot(html, tmp_path / "after.png", seek=result.trigger_time + 0.05)
    assert chroma_pixels(before, ARMED) > 500 and chroma_pixels(before, FIRED) < 50
    assert chroma_pixels(after, FIRED) > 500 and chroma_pixels(after, ARMED) < 50
    # The overlay's numbers at those times: the trigger's state and d̂ (its samples, once a
    # ghost period).
    step = round(0.01 / 0.001)
    for t, state in ((result.trigger_time - 0.02, "armed"), (result.trigger_time + 0.05, "fired")):
        k = np.flatnonzero(result.predicted_t[::step] <= t + 1e-9)[-1]
        d = result.predicted_distance[::step][k]
        text = page_title(html, SEEK % {"t": t} + HUD_TEXT % {"t": t}, budget_ms=3000)
        # After the latch no prediction is made (predictor.after_trigger): d̂ is "none".
        shown = "none" if np.isnan(d) else f"{d:.3f} m"
        assert f"trigger {state}" in text and f"d\u0302 {shown}" in text, text
