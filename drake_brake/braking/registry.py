"""The braking laws by name: `braking.controller` selects one, make_law builds it.

A new law is one module with a BrakingLaw subclass decorated with @register_law (and imported
once, e.g. from drake_brake/braking/__init__.py).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from drake_brake.braking.base import BrakingLaw, Propagation
from drake_brake.errors import DrakeBrakeError

if TYPE_CHECKING:  # params.py validates braking.controller against LAWS
    from drake_brake.braking.params import BrakingParams

LAWS: dict[str, type[BrakingLaw]] = {}


def register_law(cls: type[BrakingLaw]) -> type[BrakingLaw]:
    """Class decorator: makes `cls` the law selected by braking.controller = cls.name."""
    if not (isinstance(cls, type) and issubclass(cls, BrakingLaw)):
        raise DrakeBrakeError(f"register_law: {cls!r} is not a BrakingLaw subclass")
    if not (isinstance(cls.name, str) and cls.name):
        raise DrakeBrakeError(f"register_law: {cls.__name__} has no name")
    if not isinstance(cls.propagation, Propagation):
        raise DrakeBrakeError(f"register_law: {cls.__name__}.propagation is not a Propagation")
    if LAWS.get(cls.name, cls) is not cls:
        raise DrakeBrakeError(
            f"register_law: '{cls.name}' is already {LAWS[cls.name].__name__}, not {cls.__name__}"
        )
    LAWS[cls.name] = cls
    return cls


def law_names() -> tuple[str, ...]:
    """The registered laws' names, in registration order."""
    return tuple(LAWS)


def make_law(
    params: BrakingParams,
    *,
    effort_limit,
    control_period: float,
    default_damping=None,
    gravity_margin=None,
) -> BrakingLaw:
    """The law params.controller names, bound to params, the robot's effort limits τ_max and the
    control period; `default_damping` is the robot's own damping gains (used by laws with gains
    when params.damping is empty); `gravity_margin` (N·m per joint, default zeros) how far the
    true arm's gravity torque may exceed the model's (BrakingLaw.torque_limit)."""
    params.validate()
    return LAWS[params.controller](
        params,
        effort_limit=effort_limit,
        control_period=control_period,
        default_damping=default_damping,
        gravity_margin=gravity_margin,
    )
