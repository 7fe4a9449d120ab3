"""The trajectory log of a run (`trajectory.npz` beside its summary): every control tick's
state, torque and safety-layer signals as columns, readable with numpy alone.

Columns (N ticks, n joints), documented in docs/outputs.md: t, q, v, tau, ee, distance,
predicted_distance, fired, compute_time, holding (with a hold), joint_names, control_period,
threshold. The safety signals are per tick: what was decided at t from the state at t.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

TRAJECTORY_FILE = "trajectory.npz"


def _per_tick(logged: np.ndarray | None, ticks: int, fill: float) -> np.ndarray:
    """A safety signal per tick: a logger's sample at t_k holds what was computed at t_k−1
    (it publishes before the updates at t_k), so the value decided at tick k is sample k + 1.
    The last tick's decision is never logged: `fill` there (and everywhere without a log)."""
    out = np.full(ticks, fill, dtype=float)
    if logged is not None and len(logged) > 1:
        values = np.asarray(logged, dtype=float)[1 : ticks + 1]
        out[: len(values)] = values
    return out


def trajectory_columns(result) -> dict[str, np.ndarray]:
    """The columns of `result` (a runner.RunResult), one row per control tick."""
    ticks = len(result.t)
    safety = result.scenario.braking_enabled and len(result.fired) > 0
    d_hat = result.predicted_distance if safety else None
    columns = {
        "t": result.t,
        "q": result.q,
        "v": result.v,
        "tau": result.tau,
        "ee": result.ee,
        "distance": result.distance,
        "predicted_distance": _per_tick(d_hat, ticks, np.nan),
        "fired": _per_tick(result.fired if safety else None, ticks, np.nan),
        "compute_time": _per_tick(result.compute_time if safety else None, ticks, np.nan),
    }
    if not safety:
        columns["fired"][:] = 0.0  # no trigger: nothing ever fires
    _latched_at_end(columns["fired"])
    if result.holding is not None:
        columns["holding"] = _latched_at_end(_per_tick(result.holding, ticks, np.nan))
    return columns


def _latched_at_end(latch: np.ndarray) -> np.ndarray:
    """A latch set before the last tick is still set at it (otherwise that tick stays NaN:
    its decision was not logged)."""
    if len(latch) > 1 and latch[-2] > 0.5:
        latch[-1] = 1.0
    return latch


def write_trajectory(result, path: Path) -> Path:
    """Writes `result`'s trajectory log to `path` (npz, uncompressed: fast to write)."""
    s = result.scenario
    np.savez(
        path,
        **trajectory_columns(result),
        joint_names=np.array(result.joint_names, dtype=str),
        control_period=np.float64(s.control_period),
        threshold=np.float64(s.threshold),
    )
    return Path(path)
