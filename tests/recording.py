"""Checking a Meshcat recording offline: a headless-Chromium screenshot of the HTML file, and a
count of the pixels of a colour in it (the arm's orange shows the robot was drawn)."""

from __future__ import annotations

import html as html_module
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from drake_brake.errors import DrakeBrakeError

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "chrome")
# The LWR model's orange links (models/lwr4plus.urdf), rgb in [0, 1].
ARM_ORANGE = (0.96, 0.47, 0.0)
# No network, no GPU, no profile, no background services: the page renders from the file alone.
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def find_chromium() -> str | None:
    """Path of a Chromium-type browser on PATH, or None (Debian: `apt-get install -y chromium`)."""
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


# Scripts run in a Meshcat recording's page. Its commands (the scene, then the animation) are
# handled once their data: URLs are fetched, after the page's scripts have run.
# Once the animation has loaded: stop it at a time (s).
SEEK = """
(function seek() {
  const a = (typeof viewer === "undefined") ? null : viewer.animator;
  if (!a || a.actions.length == 0) { setTimeout(seek, 5); return; }
  a.pause(); a.seek(%(t)r); a.display_progress(%(t)r);
})();
"""
# Never load the animation: the page shows the scene as the recording holds it.
NO_ANIMATION = "viewer.animator.load = function () {};"
# Once the animation has loaded: its playback settings and time (s), as the page's title.
PLAYBACK = """
(function report() {
  const a = viewer.animator;
  if (a.actions.length == 0) { setTimeout(report, 5); return; }
  document.title = JSON.stringify({
    playing: a.playing, duration: a.duration, time: a.time,
    loop: a.actions.map(x => x.loop), repetitions: a.actions.map(x => x.repetitions),
    clamp: a.actions.map(x => x.clampWhenFinished)});
})();
"""


def with_script(html: str | Path, script: str, out: str | Path) -> Path:
    """A copy of the HTML file at `out` that runs `script` at the end of its body."""
    text = Path(html).read_text()
    if "</body>" not in text:
        raise DrakeBrakeError(f"screenshot: '{html}' has no </body> to add a script to")
    out = Path(out)
    out.write_text(text.replace("</body>", f"<script>{script}</script>\n</body>", 1))
    return out


def screenshot(
    html: str | Path,
    png: str | Path,
    *,
    size: tuple[int, int] = (800, 600),
    budget_ms: int = 10000,
    timeout: float = 60.0,
    seek: float | None = None,
    script: str = "",
) -> Path:
    """Renders the HTML file in headless Chromium and saves a PNG screenshot of it.

    budget_ms is Chromium's virtual time budget: how long the page's scripts may run (the
    recording loads and draws) before the shot. With `seek` (s) or a `script` (JavaScript), a
    copy of the page that runs them is shot instead: `seek` stops a Meshcat recording's
    animation at that time as soon as it has loaded.
    """
    html, png = Path(html).resolve(), Path(png).resolve()
    if not html.is_file():
        raise DrakeBrakeError(f"screenshot: no such HTML file '{html}'")
    if not (size[0] > 0 and size[1] > 0):
        raise DrakeBrakeError(f"screenshot: size must be positive pixels, got {size}")
    if seek is not None:
        script += SEEK % {"t": float(seek)}
    if script:
        html = with_script(html, script, png.with_suffix(".script.html"))
    args = [f"--screenshot={png}", f"--window-size={size[0]},{size[1]}"]
    done = _chromium(html, args, budget_ms=budget_ms, timeout=timeout)
    if done.returncode != 0 or not png.is_file():
        raise RuntimeError(
            f"chromium failed (exit {done.returncode}) on {html}: {done.stderr[-2000:]}"
        )
    return png


def page_title(html: str | Path, script: str, *, budget_ms: int = 2000) -> str:
    """The title of the page once `script` has run in it (a script reports through it)."""
    html = Path(html).resolve()
    page = with_script(html, script, html.with_suffix(".title.html"))
    done = _chromium(page, ["--dump-dom"], budget_ms=budget_ms, timeout=60.0)
    match = re.search(r"<title>(.*?)</title>", done.stdout, re.S)
    if done.returncode != 0 or match is None:
        raise RuntimeError(f"chromium failed (exit {done.returncode}) on {page}")
    return html_module.unescape(match.group(1))


def _chromium(html: Path, args: list[str], *, budget_ms: int, timeout: float):
    if not budget_ms > 0:
        raise DrakeBrakeError(f"screenshot: budget_ms must be > 0, got {budget_ms}")
    browser = find_chromium()
    if browser is None:
        raise DrakeBrakeError(
            "screenshot: no Chromium found on PATH (Debian: apt-get install -y chromium)"
        )
    with tempfile.TemporaryDirectory(prefix="drake_brake_chromium_") as profile:
        command = [
            browser,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            *args,
            f"--virtual-time-budget={int(budget_ms)}",
            html.as_uri(),
        ]
        # Headless Chromium now and then hangs on a loaded machine; a second try has passed.
        for attempt in range(2):
            try:
                return subprocess.run(command, capture_output=True, text=True, timeout=timeout)
            except subprocess.TimeoutExpired:
                if attempt:
                    raise
    raise AssertionError("unreachable")


def color_pixels(png: str | Path, rgb=ARM_ORANGE, *, tolerance: float = 0.2) -> int:
    """How many pixels of the image have the hue of `rgb`, lit or shaded (color_mask)."""
    return int(np.count_nonzero(color_mask(png, rgb, tolerance=tolerance)))


def color_mask(png: str | Path, rgb=ARM_ORANGE, *, tolerance: float = 0.2) -> np.ndarray:
    """The pixels of the image that have the hue of `rgb`, lit or shaded: each channel of the
    pixel, scaled so its brightest channel matches rgb's, within `tolerance` of rgb."""
    image = _rgb(png)
    target = np.asarray(rgb, dtype=float)
    peak = image.max(axis=-1, keepdims=True)
    scaled = image * (target.max() / np.maximum(peak, 1e-6))
    return np.all(np.abs(scaled - target) <= tolerance, axis=-1) & (peak[..., 0] > 0.25)


def overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two pixel masks (1: the same pixels; 0: none in common)."""
    union = np.count_nonzero(a | b)
    return np.count_nonzero(a & b) / union if union else 1.0


def _rgb(png: str | Path) -> np.ndarray:
    import matplotlib.image

    image = np.asarray(matplotlib.image.imread(str(png)), dtype=float)[..., :3]
    return image / 255.0 if image.max() > 1.0 else image  # 8-bit


def chroma_pixels(
    png: str | Path, rgb, *, min_chroma: float = 0.12, min_cosine: float = 0.95
) -> int:
    """How many pixels carry the colour `rgb` (in [0, 1]) seen through something translucent:
    a pixel's chroma (the pixel minus its grey, the mean of its channels) points the way rgb's
    does (cosine ≥ min_cosine) and is at least min_chroma long. A translucent object over the
    grey background or the grey links keeps its hue and loses saturation, so this finds the
    ghost where color_pixels (which wants the hue at full strength) would not; the background's
    faint tint is far shorter than min_chroma."""
    image = _rgb(png)
    target = np.asarray(rgb, dtype=float)
    target = target - target.mean()
    chroma = image - image.mean(axis=-1, keepdims=True)
    length = np.linalg.norm(chroma, axis=-1)
    cosine = (chroma @ target) / (np.maximum(length, 1e-9) * np.linalg.norm(target))
    return int(np.count_nonzero((length >= min_chroma) & (cosine >= min_cosine)))
