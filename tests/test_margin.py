"""safety/margin.py: NoiseMargin, the 3σ of the predicted path's displacement through the lever
arms from the state error, by hand; none without one; a malformed error refused."""

import numpy as np
import pytest

from drake_brake.errors import DrakeBrakeError
from drake_brake.safety import NoiseMargin
from drake_brake.safety.margin import MARGIN_SIGMAS

ARMS = np.array([0.9, 0.8, 0.6, 0.5, 0.3, 0.2, 0.1])  # m/rad


def test_the_margin_is_three_sigma_of_the_displacement_through_the_lever_arms():
    """σ_q + σ_v·t_stop per joint, through the lever arms, summed as independent errors."""
    sigma_q, sigma_v = np.full(7, 1e-4), np.full(7, 0.01)
    margin = NoiseMargin(lever_arms=ARMS, state_error=(sigma_q, sigma_v))
    for stop in (0.0, 0.02, 0.3):
        by_hand = MARGIN_SIGMAS * np.sqrt(np.sum((ARMS * (1e-4 + 0.01 * stop)) ** 2))
        assert margin(stop) == pytest.approx(by_hand, rel=1e-12)
    assert MARGIN_SIGMAS == 3.0
    assert margin(0.3) > margin(0.02) > margin(0.0) > 0.0  # the velocity error grows with t_stop


def test_no_state_error_is_no_margin():
    assert NoiseMargin(lever_arms=ARMS)(1.0) == 0.0
    assert NoiseMargin(lever_arms=ARMS, state_error=(np.zeros(7), np.zeros(7)))(1.0) == 0.0


@pytest.mark.parametrize(
    "state_error",
    [
        (np.full(7, -1.0), np.zeros(7)),
        (np.zeros(7), np.full(7, np.nan)),
        (np.zeros(6), np.zeros(6)),
        (np.zeros(7), np.zeros(6)),
    ],
)
def test_bad_state_error(state_error):
    with pytest.raises(DrakeBrakeError, match="state_error must be two vectors of 7 finite σ ≥ 0"):
        NoiseMargin(lever_arms=ARMS, state_error=state_error)
