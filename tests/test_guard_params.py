"""GuardParams (guard/params.py): each field's range, named in the message."""

import math

import pytest

from drake_brake.errors import DrakeBrakeError
from drake_brake.guard import GuardParams, validate_guard_params


def test_the_defaults_are_valid_at_1_khz():
    params = GuardParams()
    assert validate_guard_params(params, 1e-3) is params
    assert (params.status_channel, params.command_channel) == ("IIWA_STATUS", "IIWA_COMMAND")


@pytest.mark.parametrize(
    "change, said",
    [
        (
            {"status_timeout": 0.0015},
            r"status_timeout: must be a number of seconds in \[0.002, 1\]",
        ),
        ({"status_timeout": math.inf}, "status_timeout: must be"),
        ({"command_timeout": 2.0}, "command_timeout: must be"),
        ({"command_timeout": "0.1"}, "command_timeout: must be"),
        ({"nominal_channel": ""}, "nominal_channel: must be an LCM channel name"),
        (
            {"command_channel": "IIWA_STATUS"},
            "command_channel: 'IIWA_STATUS' is also the status channel",
        ),  # fmt: skip
    ],
)
def test_bad_values_name_the_field(change, said):
    with pytest.raises(DrakeBrakeError, match=said):
        validate_guard_params(GuardParams(**change), 1e-3)
