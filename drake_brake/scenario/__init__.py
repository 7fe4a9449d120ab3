"""Scenarios: what `drake-brake simulate` runs, as typed YAML (diagrams/*.yaml).

- config.py: the dataclasses of a scenario, each field's unit and meaning in its comment;
- checks.py: each value's range (validate_scenario), naming the field;
- load.py: reading a scenario file or text, and writing one back.
"""

from drake_brake.scenario.checks import validate_scenario
from drake_brake.scenario.config import (
    DIAGRAMS_DIR,
    MAX_SCENARIO_BYTES,
    Known,
    Motion,
    Payload,
    Scenario,
)
from drake_brake.scenario.load import load_scenario, resolve_scenario_path, scenario_to_yaml

__all__ = [
    "DIAGRAMS_DIR",
    "MAX_SCENARIO_BYTES",
    "Known",
    "Motion",
    "Payload",
    "Scenario",
    "load_scenario",
    "resolve_scenario_path",
    "scenario_to_yaml",
    "validate_scenario",
]
