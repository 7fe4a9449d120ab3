"""JointFriction: the truth's joint friction, τ_f = −viscous·q̇ − coulomb·tanh(q̇/smoothing)."""

import numpy as np
import pytest

from drake_brake.errors import DrakeBrakeError
from drake_brake.systems import JointFriction

COULOMB = [1.0, 2.0, 3.0, 4.0, 5.0, 0.5, 0.0]
VISCOUS = [0.1, 0.2, 0.0, 0.4, 0.5, 0.6, 0.7]


def test_the_force_is_the_formula():
    dut = JointFriction(n=7, coulomb=COULOMB, viscous=VISCOUS, smoothing=0.02)
    context = dut.CreateDefaultContext()
    v = np.array([0.5, -0.01, 0.002, -2.0, 0.0, 0.03, -0.4])
    dut.GetInputPort("state").FixValue(context, np.concatenate([np.full(7, 0.3), v]))
    tau = dut.GetOutputPort("generalized_force").Eval(context)
    expected = [-b * x - c * np.tanh(x / 0.02) for b, c, x in zip(VISCOUS, COULOMB, v, strict=True)]
    np.testing.assert_allclose(tau, expected, rtol=1e-14, atol=0)
    assert tau[4] == 0.0  # at rest: no force (no stiction)
    assert tau[0] == pytest.approx(-0.05 - 1.0 * np.tanh(25.0))  # ~ full Coulomb at speed
    assert dut.HasDirectFeedthrough(input_port=0, output_port=0)


def test_an_empty_list_is_no_friction():
    dut = JointFriction(n=3, viscous=[1.0, 2.0, 3.0])
    np.testing.assert_array_equal(dut.coulomb, np.zeros(3))
    np.testing.assert_allclose(dut.force([1.0, -1.0, 0.5]), [-1.0, 2.0, -1.5])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"coulomb": [1.0] * 3}, "truth.friction.coulomb: needs 7 values"),
        ({"viscous": [1.0] * 8}, "truth.friction.viscous: needs 7 values"),
        ({"coulomb": [1.0] * 6 + [-1.0]}, "truth.friction.coulomb: every value must be ≥ 0"),
        ({"smoothing": 0.0}, "truth.friction.smoothing must be > 0"),
    ],
)
def test_errors_name_the_field(kwargs, message):
    with pytest.raises(DrakeBrakeError, match=message):
        JointFriction(n=7, **kwargs)
