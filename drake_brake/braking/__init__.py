"""Braking control laws (thesis ch. 3): pure functions, and one BrakingLaw class per law, built by
name (braking.controller) with make_law from the registry."""

from drake_brake.braking.base import BrakingLaw, Propagation
from drake_brake.braking.registry import LAWS, law_names, make_law, register_law

# The laws register themselves when imported, in this order (the one the error messages list).
from drake_brake.braking.joint_damping import JointDamping, joint_damping  # isort: skip
from drake_brake.braking.hypercube import (  # isort: skip
    Hypercube,
    align_modes,
    hypercube_braking,
    hypercube_scale,
)
from drake_brake.braking.simultaneous import (  # isort: skip
    Simultaneous,
    simultaneous_braking,
    simultaneous_ratio,
)
from drake_brake.braking.params import SMOOTHINGS, BrakingParams  # isort: skip
from drake_brake.braking.smoothing import oscillation_check, small_region  # isort: skip

__all__ = [
    "LAWS",
    "SMOOTHINGS",
    "BrakingLaw",
    "BrakingParams",
    "Hypercube",
    "JointDamping",
    "Propagation",
    "Simultaneous",
    "align_modes",
    "hypercube_braking",
    "hypercube_scale",
    "joint_damping",
    "law_names",
    "make_law",
    "oscillation_check",
    "register_law",
    "simultaneous_braking",
    "simultaneous_ratio",
    "small_region",
]
