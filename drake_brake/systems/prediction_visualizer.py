"""PredictionVisualizer: draws the predicted stop in Meshcat, live and in its recording."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    HalfSpace,
    Meshcat,
    Rgba,
    Role,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_brake.checks import check_non_negative, check_positive
from drake_brake.distance import Clearance
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import Robot
from drake_brake.systems.predictor import NO_PREDICTION, PredictionResult

PREFIX = "/drake_brake/prediction"
# Translucent, and far in hue from the arm's orange, its greys and the obstacles' red, so that a
# screenshot can tell the ghost from everything else (tests/test_recording.py looks for them).
GHOST_ARMED = Rgba(0.0, 0.4, 1.0, 0.3)  # blue: the trigger has not fired
GHOST_FIRED = Rgba(0.9, 0.0, 0.9, 0.3)  # magenta: it has, the arm is braking
PATH_COLOR = Rgba(0.0, 0.3, 0.9, 1.0)
CLOSEST_COLOR = Rgba(1.0, 0.8, 0.0, 1.0)  # yellow: the closest pair path–obstacle
SHELL_COLOR = Rgba(0.85, 0.1, 0.1, 0.15)
PATH_SEGMENTS = 20  # the flange path, resampled to this many segments of equal length
PATH_RADIUS = 0.004  # m
WITNESS_RADIUS = 0.012  # m
HALF_SPACE_SIZE = 3.0  # m, the side of a half-space's shell when it has no slab drawn
# m: the ghost's shapes are drawn this much larger than the arm's, so that where the two coincide
# (the arm at rest, or braking within millimetres) the ghost wraps the arm instead of flickering
# through its surface.
GHOST_MARGIN = 0.004


@dataclasses.dataclass(frozen=True)
class GhostGeometry:
    """One shape of a robot body, as the ghost draws it."""

    body: str
    name: str
    shape: object  # a pydrake.geometry.Shape
    X_BG: RigidTransform


def robot_geometry(robot: Robot, inspector) -> list[GhostGeometry]:
    """Every body's illustration shapes (its collision shapes where it has none)."""
    plant = robot.plant
    shapes = []
    for index in plant.GetBodyIndices(robot.instance):
        body = plant.get_body(index)
        frame = plant.GetBodyFrameIdIfExists(index)
        if frame is None:
            continue
        ids = inspector.GetGeometries(frame, Role.kIllustration) or inspector.GetGeometries(
            frame, Role.kProximity
        )
        for k, g in enumerate(ids):
            shapes.append(
                GhostGeometry(
                    body.name(), str(k), inspector.GetShape(g), inspector.GetPoseInFrame(g)
                )
            )
    return shapes


def drawn_extent(inspector, geometry) -> float:
    """The edge of the square Meshcat draws for a half-space (its illustration slab of the same
    name, scene/plane.py), or HALF_SPACE_SIZE without one."""
    frame, name = inspector.GetFrameId(geometry), inspector.GetName(geometry)
    for g in inspector.GetGeometries(frame, Role.kIllustration):
        shape = inspector.GetShape(g)
        if inspector.GetName(g) == name and isinstance(shape, Box):
            return min(shape.width(), shape.depth())
    return HALF_SPACE_SIZE


def inflated(shape, margin: float, *, extent: float = HALF_SPACE_SIZE):
    """The shape grown by `margin` (m) on every side, for drawing the ε-shell: exact for a
    sphere and a capsule, a shape that holds the true ε-offset for the others (a box's rounded
    edges drawn square)."""
    if isinstance(shape, Sphere):
        return Sphere(shape.radius() + margin)
    if isinstance(shape, Capsule):
        return Capsule(shape.radius() + margin, shape.length())
    if isinstance(shape, Cylinder):
        return Cylinder(shape.radius() + margin, shape.length() + 2 * margin)
    if isinstance(shape, Box):
        return Box(
            shape.width() + 2 * margin, shape.depth() + 2 * margin, shape.height() + 2 * margin
        )
    if isinstance(shape, Ellipsoid):
        return Ellipsoid(shape.a() + margin, shape.b() + margin, shape.c() + margin)
    if isinstance(shape, HalfSpace):  # z ≤ 0 in its frame: a thin square at z = margin
        return Box(extent, extent, 1e-3)
    return None  # a mesh or a convex hull: no shell drawn


def resample(points: np.ndarray, segments: int) -> np.ndarray:
    """`segments` + 1 points along the polyline `points` (N, 3), equally spaced in arc length."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    if s[-1] <= 0.0:
        return np.repeat(points[:1], segments + 1, axis=0)
    u = np.linspace(0.0, s[-1], segments + 1)
    return np.column_stack([np.interp(u, s, points[:, i]) for i in range(3)])


def segment_pose(a: np.ndarray, b: np.ndarray) -> tuple[RigidTransform, float]:
    """The pose of a unit cylinder (along its z) drawn from a to b, and its length."""
    d = np.asarray(b, float) - np.asarray(a, float)
    length = float(np.linalg.norm(d))
    R = RotationMatrix.MakeFromOneVector(d, 2) if length > 1e-9 else RotationMatrix()
    return RigidTransform(R, 0.5 * (np.asarray(a, float) + np.asarray(b, float))), length


def first_path_end(prediction) -> int:
    """The rows of the prediction's first path (the model's own; a payload range adds the ends'
    after it, Prediction.breaks): the ghost and the drawn path are that one's."""
    return prediction.breaks[0] if prediction.breaks else len(prediction.q)


class PredictionVisualizer(LeafSystem):
    """Draws, every ``period`` s, the prediction of the BrakingTrajectoryPredictor in Meshcat:
    the ghost arm at the predicted rest configuration, the predicted flange path, the closest
    pair of points between the predicted path and the obstacles, and the obstacles' ε-shell.

    .. pydrake_system::

        name: PredictionVisualizer
        input_ports:
        - prediction
        - fired

    ``prediction`` is a :class:`~drake_brake.systems.predictor.PredictionResult`, ``fired`` the
    BrakingTrigger's output (1: fired). The ghost is the robot model's shapes at the last row of
    Prediction.q (forward kinematics on ``robot.plant``, in a context of its own), blue while the
    trigger has not fired and magenta once it has; the path is Prediction.ee (where left out,
    the end-effector path of its rows, computed at the publish rate); the closest pair is
    measured by ``clearance`` at the row of the predicted path nearest the obstacles (the
    trigger's d̂), drawn as two yellow points joined by a yellow line. With no prediction (the
    trigger brakes then) the ghost, path and pair are hidden. The ε-shell (``shell``) is every
    obstacle grown by ``threshold``; it does not move.

    Everything is under ``prefix`` in the scene tree (Open Controls → Scene shows and hides each
    part). Every transform, scale and visibility is sent with the context's time, so that while
    Meshcat records (Meshcat.StartRecording) the drawing is animated in the recording with the
    run. The objects are created by an initialization publish; the periodic and forced
    publishes only move, scale, show and hide them. No state, no outputs: drawing only.
    """

    def __init__(
        self,
        *,
        meshcat: Meshcat,
        robot: Robot,
        clearance: Clearance,
        threshold: float,
        period: float = 0.01,
        ghost: bool = True,
        shell: bool = True,
        prefix: str = PREFIX,
    ):
        super().__init__()
        check_positive("visualization.ghost_period", period, "s")
        check_non_negative("threshold", threshold, "m")
        if not prefix.startswith("/"):
            raise DrakeBrakeError(
                f"prediction visualizer: prefix must start with '/', got {prefix}"
            )
        self.meshcat = meshcat
        self.robot = robot
        self.clearance = clearance
        self.threshold = float(threshold)
        self.period = float(period)
        self.ghost, self.shell, self.prefix = bool(ghost), bool(shell), prefix
        self._geometry = robot_geometry(robot, clearance.scene_graph.model_inspector())
        self._bodies = sorted({g.body for g in self._geometry})
        self._plant_context = robot.plant.CreateDefaultContext()  # the ghost's own FK context
        self._prediction = self.DeclareAbstractInputPort(
            "prediction", AbstractValue.Make(NO_PREDICTION)
        )
        self._fired = self.DeclareVectorInputPort("fired", 1)
        self.DeclareInitializationPublishEvent(self._initialize)
        self.DeclarePeriodicPublishEvent(self.period, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)

    # --- what is drawn (pure: from the inputs in a context) ------------------------------------

    def ghost_poses(self, context) -> dict[str, RigidTransform] | None:
        """X_WB of each robot body at the predicted rest configuration; None without a
        prediction."""
        prediction = self._prediction.Eval(context).prediction
        if prediction is None:
            return None
        return self.body_poses(prediction.q[first_path_end(prediction) - 1])

    def body_poses(self, q) -> dict[str, RigidTransform]:
        """X_WB of each body the ghost draws, at robot positions q."""
        plant = self.robot.plant
        plant.SetPositions(self._plant_context, self.robot.instance, np.asarray(q, dtype=float))
        return {
            name: plant.GetBodyByName(name, self.robot.instance).EvalPoseInWorld(
                self._plant_context
            )
            for name in self._bodies
        }

    def closest_pair(self, q_path, t: float = 0.0) -> tuple[float, np.ndarray, np.ndarray]:
        """(d̂, p_WR, p_WO): the closest pair over the predicted path's rows, the obstacles at
        time `t` s (where they are now), with its witness points."""
        _, row = self.clearance.min_along(q_path, time=t)
        return self.clearance.closest_points(np.asarray(q_path)[row], time=t)

    # --- publishing -----------------------------------------------------------------------------

    def _path(self, *parts: str) -> str:
        return "/".join([self.prefix, *parts])

    def _initialize(self, context) -> EventStatus:
        m = self.meshcat
        m.Delete(self.prefix)
        if self.ghost:
            for g in self._geometry:
                for look, rgba in (("armed", GHOST_ARMED), ("fired", GHOST_FIRED)):
                    path = self._path("ghost", g.body, look, g.name)
                    m.SetObject(path, inflated(g.shape, GHOST_MARGIN) or g.shape, rgba)
                    m.SetTransform(path, g.X_BG)
            for i in range(PATH_SEGMENTS):
                m.SetObject(self._path("path", str(i)), Cylinder(PATH_RADIUS, 1.0), PATH_COLOR)
            for end in ("robot", "obstacle"):
                m.SetObject(self._path("closest", end), Sphere(WITNESS_RADIUS), CLOSEST_COLOR)
            m.SetObject(
                self._path("closest", "line"), Cylinder(0.5 * PATH_RADIUS, 1.0), CLOSEST_COLOR
            )
        if self.shell:
            self._draw_shell()
        return self._publish(context)

    def _draw_shell(self) -> None:
        """The obstacles grown by ε, once: the fixed ones (scene/world.py; a moving obstacle's
        shell would stay where it was at t = 0, so it has none)."""
        inspector = self.clearance.scene_graph.model_inspector()
        fixed = self.clearance.plant.get_source_id()
        query = self.clearance.scene_graph.get_query_output_port().Eval(
            self.clearance.scene_graph.GetMyContextFromRoot(
                self.clearance.diagram.CreateDefaultContext()
            )
        )
        for k, g in enumerate(
            sorted({p.obstacle for p in self.clearance.pairs}, key=lambda g: g.get_value())
        ):
            if not inspector.BelongsToSource(g, fixed):
                continue
            original = inspector.GetShape(g)
            shape = inflated(original, self.threshold, extent=drawn_extent(inspector, g))
            if shape is None:
                continue
            X_WG = query.GetPoseInWorld(g)
            if isinstance(original, HalfSpace):
                X_WG = X_WG @ RigidTransform([0.0, 0.0, self.threshold])
            path = self._path("shell", str(k))
            self.meshcat.SetObject(path, shape, SHELL_COLOR)
            self.meshcat.SetTransform(path, X_WG)

    def _publish(self, context) -> EventStatus:
        if not self.ghost:
            return EventStatus.DidNothing()
        m, t = self.meshcat, context.get_time()
        result = self._prediction.Eval(context)
        prediction = result.prediction if isinstance(result, PredictionResult) else None
        shown = prediction is not None
        for part in ("ghost", "path", "closest"):
            m.SetProperty(self._path(part), "visible", shown, t)
        if not shown:
            return EventStatus.Succeeded()
        fired = bool(self._fired.Eval(context)[0] > 0.5)
        end = first_path_end(prediction)
        for name, X_WB in self.body_poses(prediction.q[end - 1]).items():
            m.SetTransform(self._path("ghost", name), X_WB, t)
            m.SetProperty(self._path("ghost", name, "armed"), "visible", not fired, t)
            m.SetProperty(self._path("ghost", name, "fired"), "visible", fired, t)
        # The diagram's predictor leaves Prediction.ee out (a forward kinematics a row, every
        # tick): drawn at the publish rate, it is computed here.
        ee = (
            prediction.ee[:end]
            if len(prediction.ee)
            else self.robot.ee_positions(prediction.q[:end])
        )
        points = resample(ee, PATH_SEGMENTS)
        for i in range(PATH_SEGMENTS):
            self._segment(self._path("path", str(i)), points[i], points[i + 1], t)
        d, p_R, p_O = self.closest_pair(prediction.q, t)
        found = math.isfinite(d)
        m.SetProperty(self._path("closest"), "visible", found, t)
        if found:
            m.SetTransform(self._path("closest", "robot"), RigidTransform(p_R), t)
            m.SetTransform(self._path("closest", "obstacle"), RigidTransform(p_O), t)
            self._segment(self._path("closest", "line"), p_R, p_O, t)
        return EventStatus.Succeeded()

    def _segment(self, path: str, a: np.ndarray, b: np.ndarray, t: float) -> None:
        """A unit cylinder at `path` stretched from a to b. Meshcat's cylinder geometry runs
        along its own y (Drake turns it onto z in the object's matrix), so the length is y's."""
        X, length = segment_pose(a, b)
        self.meshcat.SetTransform(path, X, t)
        self.meshcat.SetProperty(path + "/<object>", "scale", [1.0, max(length, 1e-6), 1.0], t)
