"""Braking control laws (thesis ch. 3) as pure functions, and BrakingLaw which binds them."""

from drake_brake.braking.hypercube import align_modes, hypercube_braking, hypercube_scale
from drake_brake.braking.joint_damping import joint_damping
from drake_brake.braking.law import BrakingLaw
from drake_brake.braking.params import CONTROLLERS, SMOOTHINGS, BrakingParams
from drake_brake.braking.simultaneous import simultaneous_braking, simultaneous_ratio
from drake_brake.braking.smoothing import oscillation_check, small_region

__all__ = [
    "CONTROLLERS",
    "SMOOTHINGS",
    "BrakingLaw",
    "BrakingParams",
    "align_modes",
    "hypercube_braking",
    "hypercube_scale",
    "joint_damping",
    "oscillation_check",
    "simultaneous_braking",
    "simultaneous_ratio",
    "small_region",
]
