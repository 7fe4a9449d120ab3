"""The braking law's torque limit (BrakingLaw.torque_limit) compiled, for the kernels that
compute the law's box and clip (bang_bang.py, damping.py, varying_inertia.py)."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def joint_limit(limits, g, i):
    """BrakingLaw.torque_limit(g)[i]; limits = law.limits, rows [limit_scale·τ_max, τ_max,
    limit_scale·τ_max − gravity_margin] (NaN in g: the first)."""
    return limits[1, i] if abs(g[i]) >= limits[2, i] else limits[0, i]


@numba.njit(cache=True)
def torque_limit(limits, g):
    """BrakingLaw.torque_limit(g) in a new array."""
    out = np.empty(g.shape[0])
    for i in range(g.shape[0]):
        out[i] = joint_limit(limits, g, i)
    return out
