"""The campaign's grid: controllers × predictors × imperfections, each a scenario override text.

A run is a scenario's YAML text and one combination's override text (YAML merged on top, as
`drake-brake simulate --scenario-text`): two plain strings, which pickle to any worker. The
imperfections are those of docs/imperfect_world.md's table (benchmarks/imperfections.py),
each at its declared bound, the safety layer told of it; `UNGUARDED` is the same scenario with
no safety layer, the run that confirms the scenario collides.
"""

from __future__ import annotations

import dataclasses
import itertools

import yaml

from drake_brake.braking import SMOOTHINGS, law_names
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction import PREDICTOR_CLASSES

# The shipped 2 kg payload's shape (sphere_real.yaml), known as a range [0, 3] kg.
_COULOMB = [5, 5, 3, 3, 1, 0.5, 0.01]  # N·m
_PAYLOAD = {"mass": 2.0, "com": [0.0, 0.0, 0.05], "inertia": [0.002, 0.002, 0.002]}

# name: the override (a YAML mapping) of one imperfection, at its declared bound.
IMPERFECTIONS: dict[str, dict] = {
    "perfect": {},
    # One tick of measurement and one of actuation latency, compensated (sphere_real's).
    "latency": {"sensing": {"latency_ticks": 1}, "actuation": {"latency_ticks": 1}},
    # sphere_real's encoder and noise, filtered (3σ margin).
    "noise": {
        "sensing": {
            "position_resolution": 1.0e-5,
            "position_noise": 5.0e-4,
            "velocity_noise": 0.05,
            "seed": 1,
        }
    },
    # A 2 kg payload, known as [0, 3] kg (the prediction covers the range's ends).
    "payload": {"truth": {"payload": _PAYLOAD}, "known": {"payload_mass": [0.0, 3.0]}},
    # Coulomb friction not in the model (benchmarks/imperfections.py's).
    # Declared as known.friction too: collision detection's threshold allows for it.
    "friction": {
        "truth": {"friction": {"coulomb": _COULOMB, "smoothing": 0.05}},
        "known": {"friction": {"coulomb": _COULOMB}},
    },
    # Link masses +10 %, known as [0.9, 1.1].
    "mass": {"truth": {"mass_scale": 1.1}, "known": {"mass_scale": [0.9, 1.1]}},
}
UNGUARDED = "unguarded"


@dataclasses.dataclass(frozen=True, kw_only=True)
class Combination:
    """One cell of the grid (or the unguarded confirmation: guarded False)."""

    controller: str = ""  # a registered braking law (drake_brake.braking.LAWS)
    smoothing: str = ""  # one of SMOOTHINGS
    predictor: str = ""  # one of PREDICTOR_CLASSES
    imperfection: str = "perfect"  # one of IMPERFECTIONS
    guarded: bool = True

    @property
    def label(self) -> str:
        if not self.guarded:
            return UNGUARDED
        return f"{self.controller}/{self.smoothing} × {self.predictor} × {self.imperfection}"

    def override(self) -> str:
        """The YAML text merged on top of a scenario for this combination."""
        if not self.guarded:
            return "braking_enabled: false\n"
        tree = {
            "braking": {"controller": self.controller, "smoothing": self.smoothing},
            "predictor": {"name": self.predictor},
        }
        for key, value in IMPERFECTIONS[self.imperfection].items():
            tree[key] = {**tree.get(key, {}), **value}
        return yaml.safe_dump(tree, default_flow_style=None, sort_keys=True)


def parse_controller(text: str, default_smoothing: str) -> tuple[str, str]:
    """'simultaneous' or 'simultaneous/none' → (law, smoothing); raises DrakeBrakeError naming
    --controllers and the allowed values."""
    name, _, smoothing = text.strip().partition("/")
    smoothing = smoothing or default_smoothing
    if name not in law_names():
        raise DrakeBrakeError(
            f"--controllers: unknown controller '{name}'; allowed: {', '.join(law_names())} "
            f"(optionally /smoothing: {', '.join(SMOOTHINGS)})"
        )
    if smoothing not in SMOOTHINGS:
        raise DrakeBrakeError(
            f"--controllers: unknown smoothing '{smoothing}' in '{text}'; allowed: "
            f"{', '.join(SMOOTHINGS)}"
        )
    return name, smoothing


def check_names(flag: str, names: list[str], allowed) -> list[str]:
    """names, each one of allowed, none twice; raises DrakeBrakeError naming flag."""
    if not names:
        raise DrakeBrakeError(f"{flag}: give at least one of: {', '.join(allowed)}")
    for name in names:
        if name not in allowed:
            raise DrakeBrakeError(f"{flag}: unknown '{name}'; allowed: {', '.join(allowed)}")
    if len(set(names)) < len(names):
        raise DrakeBrakeError(f"{flag}: a name is given twice in {','.join(names)}")
    return names


def make_grid(
    *,
    controllers: list[tuple[str, str]],
    predictors: list[str],
    imperfections: list[str],
) -> list[Combination]:
    """The guarded combinations, in the order given (controllers outermost)."""
    check_names("--predictors", predictors, tuple(PREDICTOR_CLASSES))
    check_names("--imperfections", imperfections, tuple(IMPERFECTIONS))
    if len(set(controllers)) < len(controllers):
        raise DrakeBrakeError("--controllers: a controller is given twice")
    return [
        Combination(controller=c, smoothing=s, predictor=p, imperfection=i)
        for (c, s), p, i in itertools.product(controllers, predictors, imperfections)
    ]
