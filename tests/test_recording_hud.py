"""The overlay of numbers over a recording: its data and its checks."""

import json
import re

import numpy as np
import pytest

from drake_brake.errors import DrakeBrakeError
from drake_brake.recording_hud import with_hud

PAGE = "<html><body><div id='meshcat-pane'></div></body></html>"


def test_the_overlay_carries_the_numbers_before_the_end_of_the_body():
    html = with_hud(
        PAGE, t=[0.0, 0.01, 0.02], distance=[0.2, np.nan, 0.04], fired=[0, 1, 1], threshold=0.05
    )
    assert html.startswith(PAGE[: PAGE.index("</body>")]) and html.endswith("</body></html>")
    data = json.loads(re.search(r"const data = (\{.*?\});", html).group(1))
    assert data == {"t": [0.0, 0.01, 0.02], "d": [0.2, None, 0.04], "fired": [0, 1, 1], "eps": 0.05}


@pytest.mark.parametrize(
    "page, t, match",
    [
        (PAGE, [], r"must be as long and not empty"),
        (PAGE, [0.0, 1.0], r"must be as long"),
        ("<html></html>", [0.0], r"has no </body>"),
    ],
)
def test_bad_input_is_refused(page, t, match):
    with pytest.raises(DrakeBrakeError, match=match):
        with_hud(page, t=t, distance=[0.1], fired=[0], threshold=0.05)
