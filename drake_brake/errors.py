"""The project's own exception type."""


class DrakeBrakeError(ValueError):
    """Invalid input to drake_brake.

    The message names the offending field and the range it may take, so that a scenario file, a
    command-line argument or a library call can be fixed from the message alone.
    """
