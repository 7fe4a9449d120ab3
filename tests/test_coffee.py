"""diagrams/coffee.yaml (thesis Fig. 5.3): unguarded the arm hits the person; guarded in
`bounded` mode it stops with the person clear throughout, and the recording shows them walk."""

import base64
import re

import numpy as np
import pytest
from pydrake.geometry import Meshcat

from drake_brake.runner import run
from drake_brake.scenario import load_scenario

PERSON_STOPS = 1.30625  # s, coffee.yaml: the end of the walk
REACH_ENDS = 2.4  # s


def animation_tracks(html: str) -> dict[str, list]:
    """{Meshcat path: [(frame, [x, y, z]), ...]} of the recording's position tracks."""
    msgpack = pytest.importorskip("msgpack")
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    for blob in blobs:
        message = msgpack.unpackb(base64.b64decode(blob), raw=False, strict_map_key=False)
        if message.get("type") == "set_animation":
            return {
                a["path"]: [(k["time"], k["value"]) for k in track["keys"]]
                for a in message["animations"]
                for track in a["clip"]["tracks"]
                if track["name"] == ".position"
            }
    return {}


def test_unguarded_the_arm_hits_the_person():
    summary = run(load_scenario("coffee", override="braking_enabled: false\nduration: 1.8")).summary
    assert summary["collided"]
    assert summary["min_distance_m"] < -0.05  # 0.069 m: the deepest pair of convex pieces


@pytest.mark.slow
def test_guarded_bounded_the_person_stays_clear_and_is_drawn_walking():
    scenario = load_scenario("coffee")
    assert scenario.scene.moving_mode == "bounded"
    result = run(scenario, meshcat=Meshcat())
    s = result.summary
    assert s["braked"] and not s["collided"]
    # Throughout: the person walked to their stop point and reached, the arm at rest.
    assert result.t[-1] > REACH_ENDS
    assert np.all(result.distance > 0.0)
    separation = s["separation"]
    assert separation["moving_mode"] == "bounded" and not separation["speed_bound_exceeded"]
    assert separation["human_speed_m_s"] == 1.6
    assert separation["S_h_m"] == pytest.approx(1.6 * (0.001 + separation["braking_time_s"]))
    tracks = animation_tracks(result.recording_html)
    trunk = [v for p, v in tracks.items() if p.endswith("obstacle_0_person_trunk_0")]
    assert trunk, sorted(tracks)[:5]
    x = [value[0] for _, value in trunk[0]]
    assert x[0] == pytest.approx(-2.6) and x[-1] == pytest.approx(-0.75)
    assert len(set(np.round(x, 3))) > 10  # drawn moving, not jumping
