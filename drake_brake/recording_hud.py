"""The numbers over a Meshcat recording: the trigger's d̂, ε and its state at the time shown.

Meshcat draws no text, and its recordings animate transforms and properties only; the
recording's HTML is a page of its own, so the numbers are added to it as a small overlay that
follows the animation's time (played, paused or scrubbed in Open Controls → Animations). Its
text is grey: the colours in the picture are the 3D drawing's alone (the ghost's, tested).
"""

from __future__ import annotations

import json
import math

import numpy as np

from drake_brake.errors import DrakeBrakeError

_HUD = """
<div id="drake-brake-hud" style="position: fixed; left: 10px; top: 10px; padding: 6px 10px;
  font: 14px monospace; color: #222; background: rgba(255, 255, 255, 0.85); border-radius: 4px;
  pointer-events: none; white-space: pre"></div>
<script>
(function () {
  const data = %s;
  const hud = document.getElementById("drake-brake-hud");
  function show() {
    const now = (typeof viewer === "undefined") ? 0 : viewer.animator.time;
    let lo = 0, hi = data.t.length - 1;
    while (lo < hi) {  // the last sample at or before now
      const mid = (lo + hi + 1) >> 1;
      if (data.t[mid] <= now + 1e-9) { lo = mid; } else { hi = mid - 1; }
    }
    const d = data.d[lo], fired = data.fired[lo];
    hud.textContent = "t " + now.toFixed(3) + " s\\n" +
      "predicted stop to obstacle d\u0302 " + (d === null ? "none" : d.toFixed(3) + " m") +
      "  (\u03b5 " + data.eps.toFixed(3) + " m)\\n" +
      (fired ? "trigger fired: braking" : "trigger armed");
    requestAnimationFrame(show);
  }
  show();
})();
</script>
"""


def with_hud(
    html: str, *, t: np.ndarray, distance: np.ndarray, fired: np.ndarray, threshold: float
) -> str:
    """The recording's HTML with the overlay: at each time `t` (s, increasing) the trigger's d̂
    (`distance`, m; NaN: none could be computed) and whether it had fired (`fired`, 0/1)."""
    t, distance, fired = (np.asarray(x, dtype=float).ravel() for x in (t, distance, fired))
    if not (len(t) == len(distance) == len(fired)) or len(t) == 0:
        raise DrakeBrakeError(
            f"recording overlay: t, distance and fired must be as long and not empty, got "
            f"{len(t)}, {len(distance)}, {len(fired)}"
        )
    if "</body>" not in html:
        raise DrakeBrakeError("recording overlay: the recording's HTML has no </body>")
    data = {
        "t": [round(float(x), 6) for x in t],
        "d": [round(float(x), 6) if math.isfinite(x) else None for x in distance],
        "fired": [int(x > 0.5) for x in fired],
        "eps": float(threshold),
    }
    return html.replace("</body>", _HUD % json.dumps(data, separators=(",", ":")) + "</body>", 1)
