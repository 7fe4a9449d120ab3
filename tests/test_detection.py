"""Collision detection in the layer (detection.enabled): no alarm without contact in any shipped
scenario or campaign imperfection, at their declared bounds; an undeclared friction raises it."""

import json

import pytest

from drake_brake.campaign.grid import IMPERFECTIONS
from drake_brake.runner import format_summary, run
from drake_brake.scenario import DIAGRAMS_DIR, load_scenario

SHIPPED = sorted(p.stem for p in DIAGRAMS_DIR.glob("*.yaml"))
ON = "detection: {enabled: true}"


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_no_shipped_scenario_raises_the_alarm(name):
    detection = run(load_scenario(name, override=ON)).summary["detection"]
    assert detection is not None and not detection["alarm"], detection
    assert detection["peak_ratio"] < 1.0 and detection["failures"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("imperfection", sorted(set(IMPERFECTIONS) - {"perfect"}))
def test_no_campaign_imperfection_at_its_bound_raises_it(imperfection):
    override = json.dumps({**IMPERFECTIONS[imperfection], "detection": {"enabled": True}})
    detection = run(load_scenario("sphere", override=override)).summary["detection"]
    assert not detection["alarm"], (imperfection, detection)


def test_friction_not_declared_raises_it_and_the_summary_says_when():
    override = (
        "{detection: {enabled: true}, duration: 0.2, "
        "truth: {friction: {coulomb: [5, 5, 3, 3, 1, 0.5, 0.01], smoothing: 0.05}}}"
    )
    summary = run(load_scenario("sphere", override=override)).summary
    detection = summary["detection"]
    assert detection["alarm"] and 0.0 < detection["time_s"] < 0.2
    assert detection["peak_ratio"] > 1.0
    assert f"collision detection: alarm at {detection['time_s']:.3f} s" in format_summary(summary)


def test_without_detection_the_summary_has_none():
    assert run(load_scenario("sphere", override="duration: 0.05")).summary["detection"] is None
