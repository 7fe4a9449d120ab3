"""A recorded lcmlog through the guard, as if it had been there: where it would have braked."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from drake import lcmt_iiwa_status
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from drake_brake.errors import DrakeBrakeError
from drake_brake.guard.guard import Guard
from drake_brake.guard.params import GuardParams
from drake_brake.model import make_model
from drake_brake.paths import what_is
from drake_brake.scenario import Scenario
from drake_brake.systems.failsafe import SAFETY_ERRORS

LOG_SYNC_WORD = b"\xed\xa1\xda\x01"  # how every event of an LCM log file begins
# s of status time replayed after the guard braked: the braking torque's first ticks.
AFTER_BRAKING = 0.01


@dataclasses.dataclass(frozen=True)
class ReplayResult:
    """What the guard would have done on a log (times in s from its first status, by the
    statuses' utime: the driver's clock)."""

    statuses: int  # status messages replayed
    commands: int  # command messages replayed
    duration: float  # s, status time from the first status to the last replayed
    braked_at: float | None  # s, the guard's first braking tick (None: it never braked)
    fired_at: float | None  # s, the trigger's firing (None: it did not fire)
    fault: str  # the monitor's first fault ('' without one)
    state: np.ndarray | None  # [q; q̇] the guard read at braked_at (rad, rad/s)
    predicted_distance: float | None  # m, d̂ at braked_at
    distance: float | None  # m, the model's distance to the obstacles at that q


def check_log(path: Path, flag: str = "--replay") -> Path:
    """The log file, or DrakeBrakeError naming `flag` if it is missing or not an LCM log."""
    path = Path(path).expanduser()
    found = what_is(path)
    if found == "missing":
        raise DrakeBrakeError(f"{flag}: no such file '{path}'")
    if found is not None:
        raise DrakeBrakeError(f"{flag}: '{path}' is {found}; give an LCM log file (.lcmlog)")
    with path.open("rb") as f:
        if f.read(4) != LOG_SYNC_WORD:
            raise DrakeBrakeError(
                f"{flag}: '{path}' is not an LCM log (it does not begin with LCM's event sync "
                "word); record one with lcm-logger or DrakeLcm('file://...?mode=w')"
            )
    return path


def replay(path: Path | str, scenario: Scenario, params: GuardParams | None = None) -> ReplayResult:
    """Runs the log's messages on params.status_channel and params.nominal_channel through a
    Guard in log order, each status at its own time (its utime from the first status's), a
    command at the time of the status before it; stops AFTER_BRAKING after the guard braked.
    The guard's own commands go to a private in-process LCM, nowhere else."""
    params = GuardParams() if params is None else params
    path = check_log(path).absolute()
    guard = Guard(scenario=scenario, lcm=DrakeLcm("memq://"), params=params)
    guard.warm_up()
    simulator = Simulator(guard)
    context = simulator.get_mutable_context()
    simulator.Initialize()
    run = _Run(guard, simulator, params)
    reader = DrakeLcm(f"file://{path}?mode=r&speed=0")
    reader.SubscribeAllChannels(run.handle)
    while reader.HandleSubscriptions(0) > 0 and not run.done:
        pass
    if run.statuses == 0:
        found = ", ".join(sorted(run.channels)) or "none"
        raise DrakeBrakeError(
            f"--replay: '{path}' has no message on the status channel "
            f"'{params.status_channel}' (channels in it: {found}); name it with --status-channel"
        )
    if run.braked_at is None:  # the last status's tick
        simulator.AdvanceTo(context.get_time() + 2 * scenario.control_period)
    fired_at = guard.layer.trigger.GetOutputPort("time_fired").Eval(
        guard.layer.trigger.GetMyContextFromRoot(context)
    )[0]
    fired = guard.GetOutputPort("fired").Eval(context)[0] > 0.5
    state = run.state
    distance = None
    if state is not None:
        clearance = make_model(scenario).clearance
        distance = float(clearance.distances_along(state[None, : len(state) // 2])[0])
    return ReplayResult(
        statuses=run.statuses,
        commands=run.commands,
        duration=run.t_last,
        braked_at=run.braked_at,
        fired_at=float(fired_at) if fired else None,
        fault=guard.fault_text(context),
        state=state,
        predicted_distance=run.predicted_distance,
        distance=distance,
    )


class _Run:
    """The replay's progress: feeds each logged message to the guard's LCM at its time."""

    def __init__(self, guard: Guard, simulator: Simulator, params: GuardParams):
        self.guard, self.simulator, self.params = guard, simulator, params
        self.statuses = self.commands = 0
        self.channels: set[str] = set()
        self.utime0 = None
        self.t_last = 0.0
        self.braked_at = self.state = self.predicted_distance = None
        self.done = False
        self._stop = None

    def handle(self, channel: str, data: bytes) -> None:
        self.channels.add(channel)
        if self.done or channel not in (self.params.status_channel, self.params.nominal_channel):
            return
        context = self.simulator.get_mutable_context()
        if channel == self.params.status_channel:
            try:
                utime = lcmt_iiwa_status.decode(data).utime
            except SAFETY_ERRORS:  # the guard faults on it, at the time it arrived
                utime = None
            if utime is not None:
                self.utime0 = utime if self.utime0 is None else self.utime0
                self._advance(max((utime - self.utime0) / 1e6, context.get_time()))
            t = context.get_time()
            self.statuses += 1
            self.t_last = t
        else:
            self.commands += 1
        self.guard.lcm.Publish(channel, data)

    def _advance(self, t: float) -> None:
        """Advances the guard to t, tick by tick while it has not braked, noting the first
        tick at which it did."""
        simulator, guard = self.simulator, self.guard
        context = simulator.get_mutable_context()
        period = guard.monitor.period
        while context.get_time() < t - 1e-12 and not self.done:
            simulator.AdvanceTo(min(t, context.get_time() + period))
            if self.braked_at is None and guard.GetOutputPort("braking").Eval(context)[0] > 0.5:
                self.braked_at = context.get_time()
                self.state = guard.GetOutputPort("state").Eval(context).copy()
                self.predicted_distance = float(
                    guard.GetOutputPort("predicted_distance").Eval(context)[0]
                )
                self._stop = self.braked_at + AFTER_BRAKING
            if self._stop is not None and context.get_time() >= self._stop:
                self.done = True


def format_replay(result: ReplayResult, log: Path | str) -> str:
    """The replay's summary for the command line."""
    lines = [
        f"replayed {log}: {result.statuses} statuses, {result.commands} commands over "
        f"{result.duration:.3f} s (status time)"
    ]
    if result.braked_at is None:
        lines.append("the guard would not have braked")
        return "\n".join(lines)
    why = "the trigger fired" if result.fired_at is not None else "a fault"
    if result.fault:
        why += f" (fault {result.fault})" if result.fired_at is not None else f": {result.fault}"
    n = len(result.state) // 2
    lines += [
        f"the guard would have braked at t = {result.braked_at:.4f} s after the first status: "
        f"{why}",
        f"  predicted distance d̂ = {result.predicted_distance:.4f} m; distance to the "
        f"obstacles there {result.distance:.4f} m",
        f"  q = [{_numbers(result.state[:n])}] rad",
        f"  q̇ = [{_numbers(result.state[n:])}] rad/s",
    ]
    return "\n".join(lines)


def _numbers(x: np.ndarray) -> str:
    return ", ".join(f"{v:.4f}" for v in x)
