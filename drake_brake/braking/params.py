"""Parameters of the braking controllers, validated in one place."""

import dataclasses
import math

from drake_brake.braking.registry import LAWS, law_names
from drake_brake.errors import DrakeBrakeError

SMOOTHINGS = ("none", "small_region", "oscillation_check")


# No `from __future__ import annotations` here: yaml_load_typed reads the field types at runtime.
@dataclasses.dataclass
class BrakingParams:
    """Which braking law, and its gains. Loadable from YAML (all fields have defaults)."""

    # The braking law, one of the registered laws (drake_brake.braking.LAWS): joint_damping
    # (§3.2), hypercube (Algorithm 1) or simultaneous (Algorithm 2).
    controller: str = "simultaneous"
    # none, small_region (3.11) or oscillation_check (Algorithm 3). Meant for the bang-bang laws
    # (hypercube, simultaneous); oscillation_check also keeps joint_damping stable at 1 kHz.
    smoothing: str = "oscillation_check"
    # Fraction of the effort limits τ_max the braking torque may use, in (0, 1] (thesis: 0.5);
    # a joint whose weight it cannot hold uses up to τ_max (BrakingLaw.torque_limit).
    limit_scale: float = 0.5
    # Joint damping gains K_d, N·m·s/rad, one per joint, ≥ 0 (joint_damping only); empty: the
    # robot's own default gains (make_law's default_damping).
    damping: list[float] = dataclasses.field(default_factory=list)
    # ε of the small-region smoothing (3.11), rad/s, > 0: once max |q̇_i| < ε the torque fades
    # as max |q̇_i|/ε. The fade acts as a damping of rate a/ε (a: deceleration), stable held for
    # dt only if a·dt/ε < 2; the LWR decelerates at up to ~80 rad/s² at half torque: 0.2 has margin.
    small_region_velocity: float = 0.2

    def __post_init__(self):
        self.validate()

    def validate(self) -> "BrakingParams":
        """Raises DrakeBrakeError naming the first bad field. The damping's length is the law's to
        check (make_law), which knows the robot and its default gains."""
        if self.controller not in law_names():
            raise DrakeBrakeError(
                f"braking.controller: unknown '{self.controller}'; "
                f"allowed: {', '.join(law_names())}"
            )
        if self.smoothing not in SMOOTHINGS:
            raise DrakeBrakeError(
                f"braking.smoothing: unknown '{self.smoothing}'; allowed: {', '.join(SMOOTHINGS)}"
            )
        if not (math.isfinite(self.limit_scale) and 0.0 < self.limit_scale <= 1.0):
            raise DrakeBrakeError(f"braking.limit_scale must be in (0, 1], got {self.limit_scale}")
        if not all(math.isfinite(k) and k >= 0.0 for k in self.damping):
            raise DrakeBrakeError(
                f"braking.damping: every gain must be finite and ≥ 0 N·m·s/rad, got {self.damping}"
            )
        if self.damping and not LAWS[self.controller].uses_damping:
            users = ", ".join(name for name, law in LAWS.items() if law.uses_damping)
            raise DrakeBrakeError(
                f"braking.damping: only {users} uses gains, and braking.controller is "
                f"'{self.controller}' (remove braking.damping or choose {users})"
            )
        if not (math.isfinite(self.small_region_velocity) and self.small_region_velocity > 0):
            raise DrakeBrakeError(
                f"braking.small_region_velocity must be > 0 rad/s, got {self.small_region_velocity}"
            )
        return self
