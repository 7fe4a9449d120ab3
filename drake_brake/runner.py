"""Running a scenario's diagram: `run(scenario)` simulates it and returns the logs and summary.

The `drake-brake simulate` command (drake_brake.commands.simulate) and the diagram scripts in
diagrams/ call it; tests reuse it.
"""

from __future__ import annotations

import contextlib
import copy
import gc
import math
import time

import numpy as np
from pydrake.geometry import Meshcat, MeshcatAnimation
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, EventStatus

from drake_brake.clock import Clock, system_clock
from drake_brake.diagram import Handles, make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.layer.parts import PredictorFactory
from drake_brake.recording_hud import with_hud
from drake_brake.run_result import RunResult, collect
from drake_brake.scenario import Scenario
from drake_brake.summary import format_summary, summarize

__all__ = ["RunResult", "collect", "format_summary", "make_simulator", "run", "summarize"]


def make_simulator(
    diagram: Diagram, h: Handles, scenario: Scenario, *, realtime_rate: float = 0.0
) -> Simulator:
    """A Simulator of the scenario's diagram: its SimulatorConfig applied, the arm at rest at
    motion.initial, and (when braking) a monitor that ends the run `settle` s after rest."""
    if not (math.isfinite(realtime_rate) and realtime_rate >= 0.0):
        raise DrakeBrakeError(f"realtime_rate must be ≥ 0, got {realtime_rate}")
    simulator = Simulator(diagram)
    config = copy.copy(scenario.simulator)
    config.target_realtime_rate = realtime_rate
    ApplySimulatorConfig(config, simulator)
    context = simulator.get_mutable_context()
    plant_context = h.plant.GetMyMutableContextFromRoot(context)
    h.plant.SetPositions(plant_context, np.asarray(scenario.motion.initial, dtype=float))
    h.plant.SetVelocities(plant_context, np.zeros(h.plant.num_velocities()))
    h.nominal.latch(h.nominal.GetMyMutableContextFromRoot(context))  # the logs' τ at t = 0
    if h.trigger is not None:
        simulator.set_monitor(_StopAfterRest(diagram, h, scenario, context))
        h.layer.warm_up()  # the first tick then pays no one-time costs, as on a robot
    return simulator


# s of wall time between two progress reports of a run (run(progress=...)).
PROGRESS_EVERY_S = 10.0


class _Progress:
    """Simulator monitor: calls progress(t, wall_s) at most every `every` s of wall time, then
    the monitor it wraps (if any)."""

    def __init__(self, progress, every: float, inner=None):
        self._progress, self._every, self._inner = progress, every, inner
        self._start = self._last = time.perf_counter()

    def __call__(self, root_context) -> EventStatus:
        now = time.perf_counter()
        if now - self._last >= self._every:
            self._last = now
            self._progress(root_context.get_time(), now - self._start)
        return self._inner(root_context) if self._inner is not None else EventStatus.DidNothing()


class _StopAfterRest:
    """Simulator monitor: terminates `settle` s after the arm first rests once braking began."""

    def __init__(self, diagram: Diagram, h: Handles, scenario: Scenario, context):
        self._diagram, self._plant, self._scenario = diagram, h.plant, scenario
        self._fired = h.trigger.GetOutputPort("fired")
        self._trigger_context = h.trigger.GetMyContextFromRoot(context)
        self._plant_context = h.plant.GetMyContextFromRoot(context)
        self._rest_since = None

    def __call__(self, root_context) -> EventStatus:
        if not self._fired.Eval(self._trigger_context)[0] > 0.5:
            return EventStatus.DidNothing()
        v = self._plant.GetVelocities(self._plant_context)
        t = root_context.get_time()
        if self._rest_since is None and np.all(np.abs(v) <= self._scenario.rest_velocity):
            self._rest_since = t
        if self._rest_since is not None and t - self._rest_since >= self._scenario.settle:
            return EventStatus.ReachedTermination(self._diagram, "at rest after braking")
        return EventStatus.DidNothing()


@contextlib.contextmanager
def frozen_heap():
    """Within it, the objects that existed when it began (the diagrams and models built
    before: a great many) are out of the garbage collector's passes (gc.freeze), so that a
    collection within a control tick traverses only what the run itself allocated, as a
    real-time process would set itself up: a pass over all of them can take a whole control
    period (benchmarks/latency.py times the ticks). Given back after (gc.unfreeze, unless frozen
    before), so that a campaign's finished runs are still collected."""
    frozen_before = gc.get_freeze_count() > 0
    gc.freeze()
    try:
        yield
    finally:
        if not frozen_before:
            gc.unfreeze()


def run(
    scenario: Scenario,
    *,
    meshcat: Meshcat | None = None,
    realtime_rate: float = 0.0,
    predictor_factory: PredictorFactory | None = None,
    progress=None,
    progress_every: float = PROGRESS_EVERY_S,
    clock: Clock = system_clock,
) -> RunResult:
    """Simulates `scenario`; with `meshcat`, shows it there and keeps a recording of it.

    realtime_rate > 0 paces the simulation (1.0: wall clock) for a person watching live;
    predictor_factory(robot, law), if given, replaces the scenario's predictor;
    progress(t, wall_s), if given, is called every `progress_every` s of wall time;
    clock times the safety layer's ticks (drake_brake/clock.py).
    """
    diagram, h = make_diagram(
        scenario, meshcat=meshcat, predictor_factory=predictor_factory, clock=clock
    )
    simulator = make_simulator(diagram, h, scenario, realtime_rate=realtime_rate)
    if progress is not None:
        simulator.set_monitor(_Progress(progress, progress_every, simulator.get_monitor()))
    if meshcat is not None:
        start_recording(meshcat, scenario)
    simulator.Initialize()
    first_frame = simulator.get_context().Clone() if meshcat is not None else None
    with frozen_heap():
        start = time.perf_counter()
        simulator.AdvanceTo(scenario.duration)
        wall_time = time.perf_counter() - start
    result = collect(scenario, h, simulator.get_context(), wall_time=wall_time)
    if meshcat is not None:
        result.recording_html = _with_numbers(finish_recording(meshcat, h, first_frame), result)
        result.summary = summarize(result)
    return result


def _with_numbers(html: str, r: RunResult) -> str:
    """The recording with the trigger's d̂ and state over it, once a ghost period (the
    prediction's drawing) when it is drawn; unchanged without braking."""
    s = r.scenario
    if not (s.braking_enabled and s.visualization.ghost) or len(r.predicted_t) == 0:
        return html
    step = max(1, round(s.visualization.ghost_period / s.control_period))
    return with_hud(
        html,
        t=r.predicted_t[::step],
        distance=r.predicted_distance[::step],
        fired=r.fired[::step],
        threshold=s.threshold,
    )


def start_recording(meshcat: Meshcat, scenario: Scenario) -> None:
    """Points the camera at the scene and starts a recording before the simulator initializes:
    the initialization publishes (the arm at motion.initial) are its first frame. One frame per
    publish of the faster of the arm's and the prediction's drawings."""
    view = scenario.visualization
    meshcat.SetCameraPose(np.asarray(view.camera, float), np.asarray(view.target, float))
    meshcat.DeleteRecording()
    period = view.publish_period
    if scenario.braking_enabled and view.ghost:
        period = min(period, view.ghost_period)
    meshcat.StartRecording(frames_per_second=1.0 / period, set_visualizations_while_recording=True)


def finish_recording(meshcat: Meshcat, h: Handles, first_frame) -> str:
    """Stops the recording, draws the run's first frame again (the scene a recording opens on;
    otherwise the last one sent), and returns the self-contained HTML of the recording, which
    plays once by itself when opened and stays on its last frame."""
    meshcat.StopRecording()
    for system in (h.visualizer, h.prediction_visualizer):
        if system is not None:  # not recording any more: sent to the scene only
            system.ForcedPublish(system.GetMyContextFromRoot(first_frame))
    animation = meshcat.get_mutable_recording()
    animation.set_autoplay(True)
    animation.set_loop_mode(MeshcatAnimation.LoopMode.kLoopOnce)
    animation.set_repetitions(1)
    animation.set_clamp_when_finished(True)
    meshcat.PublishRecording()
    return meshcat.StaticHtml()
