"""Moving obstacles: the motion's schema and checks, the ObstaclePoses system, the
moving geometry in SceneGraph and the Clearance against the same obstacle fixed where it is."""

import math

import numpy as np
import pytest
from pydrake.geometry import FrameId, FramePoseVector

from drake_brake.errors import DrakeBrakeError
from drake_brake.scenario import load_scenario
from drake_brake.scene import Box, Person, Sphere
from drake_brake.scene.obstacle_motion import ObstacleMotion
from drake_brake.systems.obstacle_poses import ObstaclePoses

UPRIGHT = np.zeros(7)
TILT = np.array([0.0, 0.9, 0.0, 0.0, 0.0, 0.0, 0.0])  # the arm leaning towards −x


def walking(**kwargs):
    return ObstacleMotion(**kwargs)


# --- the scenario's motion: validation naming the field and the range ------------------------


@pytest.mark.parametrize(
    "motion, match",
    [
        ("{velocity: [0, 1]}", r"obstacles\[0\]\.motion\.velocity must be 3 finite numbers"),
        (
            "{times: [0, 1, 1], offsets: [[0, 0, 0], [0, 0, 1], [0, 0, 2]]}",
            r"motion\.times must be strictly increasing \(s\).*times\[2\] = 1.0 ≤ times\[1\]",
        ),
        ("{times: [-1, 1], offsets: [[0, 0, 0], [0, 0, 1]]}", r"motion\.times must be in \[0, "),
        (
            "{times: [0, 1.0e308], offsets: [[0, 0, 0], [0, 0, 1]]}",
            r"motion\.times must be in \[0, 100000\] s",
        ),
        (
            "{velocity: [0, 0, 1.0e308]}",
            r"motion\.velocity must be ≤ 1000 m/s, got \[0\.0, 0\.0, 1e",
        ),
        ("{velocity: [0, 0, 101]}", r"motion: its peak speed must be ≤ 100 m/s, got 101 m/s"),
        (
            "{times: [0, 1.0e-9], offsets: [[0, 0, 0], [0, 0, 1]]}",
            r"motion\.times must be strictly increasing \(s\), by more than 1e-06 s",
        ),
        (
            "{velocity: [0, 0, 1], speed_bound: 1.0e308}",
            r"motion\.speed_bound must be in \[0, 100\] m/s",
        ),
        ("{times: [0, 1], offsets: [[0, 0, 0]]}", r"motion\.offsets: needs one offset per time"),
        (
            "{velocity: [0, 0, 1], speed_bound: -2}",
            r"motion\.speed_bound must be in \[0, 100\] m/s \(or -1",
        ),
        ("{velocity: [0, 0, 1], profile: cubic}", r"motion\.profile: unknown 'cubic'; allowed"),
        ("{speed_bound: 1.0}", r"motion: needs a velocity \(m/s, 3 numbers\) or waypoints"),
        (
            "{velocity: [0, 0, 1], times: [0], offsets: [[0, 0, 0]]}",
            r"motion: give either velocity or times and offsets",
        ),
        ("{velocit: [0, 0, 1]}", r"motion\.velocit: unknown key; allowed: velocity, times"),
        (
            "{times: [0, 1], offsets: [[0, 0, 0], [0, 0, 1.0e308]]}",
            r"motion\.offsets\[1\] must have every coordinate in \[-100, 100\] m",
        ),
    ],
)
def test_a_bad_motion_is_refused_naming_the_field(motion, match):
    with pytest.raises(DrakeBrakeError, match=match):
        load_scenario("sphere", override=f"scene: {{obstacles: [!Sphere {{motion: {motion}}}]}}")


def test_bad_moving_mode_and_person_fields():
    with pytest.raises(DrakeBrakeError, match=r"scene\.moving_mode: unknown 'guess'; allowed: kno"):
        load_scenario("sphere", override="scene: {moving_mode: guess}")
    with pytest.raises(DrakeBrakeError, match=r"obstacles\[0\]\.reach_angle must be in \[0, π/2\]"):
        load_scenario("sphere", override="scene: {obstacles: [!Person {reach_angle: 2.0}]}")
    with pytest.raises(DrakeBrakeError, match=r"reach_times must be \[start, end\] s"):
        load_scenario("sphere", override="scene: {obstacles: [!Person {reach_times: [1, 0]}]}")
    with pytest.raises(
        DrakeBrakeError, match=r"position must have every coordinate in \[-100, 100"
    ):
        load_scenario("sphere", override="scene: {obstacles: [!Person {position: [1.0e308, 0]}]}")


def test_offsets_and_peak_speeds():
    constant = Sphere(motion=walking(velocity=[0.0, 0.5, 0.0]))
    assert constant.offset(2.0) == pytest.approx([0.0, 1.0, 0.0])
    assert constant.offset(-1.0) == pytest.approx([0.0, 0.0, 0.0])  # from t = 0 on
    assert constant.peak_speed() == pytest.approx(0.5)
    line = walking(times=[1.0, 2.0], offsets=[[0, 0, 0], [1.6, 0, 0]], profile="linear")
    o = Sphere(motion=line)
    for t, x in ((0.0, 0.0), (1.0, 0.0), (1.5, 0.8), (2.0, 1.6), (5.0, 1.6)):  # held after
        assert o.offset(t)[0] == pytest.approx(x)
    assert o.peak_speed() == pytest.approx(1.6)
    jerk = Sphere(motion=walking(times=[0.0, 1.0], offsets=[[0, 0, 0], [1.0, 0, 0]]))
    assert jerk.offset(0.5)[0] == pytest.approx(0.5)
    speeds = np.abs(np.diff([jerk.offset(t)[0] for t in np.linspace(0, 1, 10001)])) / 1e-4
    assert speeds.max() == pytest.approx(jerk.peak_speed(), rel=1e-6)  # 1.875 m/s
    assert Sphere(motion=walking(velocity=[1, 0, 0], speed_bound=2.0)).speed_bound() == 2.0


def test_a_person_reaching_stays_within_its_peak_speed():
    person = Person(position=[0.0, 0.0], reach_times=[0.0, 0.8], reach_angle=1.2)
    dt = 1e-4
    times = np.arange(0.0, 0.8, dt)
    fastest = 0.0
    for t in times[::40]:
        a, b = person.geometry_poses(t), person.geometry_poses(t + dt)
        for X, Y in zip(a, b, strict=True):
            # The cylinders' rim ends and the cup's surface: farthest points from the shoulder.
            for p in ([0, 0, 0.175], [0.05, 0, 0.175], [0, 0.05, -0.175], [0.07, 0, 0]):
                fastest = max(fastest, np.linalg.norm((Y @ np.array(p)) - (X @ np.array(p))) / dt)
    assert 0.5 < fastest <= person.peak_speed()


# --- the ObstaclePoses system ------------------------------------------------------------------


def test_obstacle_poses_ports_and_poses_at_given_times():
    moving = Sphere(center=[1.0, 0.0, 0.5], motion=walking(velocity=[0.0, 0.2, 0.0]))
    person = Person(position=[2.0, 1.0], heading=math.pi / 2)
    frames = [[FrameId.get_new_id()], [FrameId.get_new_id() for _ in person.parts()]]
    dut = ObstaclePoses(obstacles=[moving, person], frame_ids=frames)
    assert dut.num_input_ports() == 0 and dut.num_output_ports() == 1
    assert dut.get_output_port().get_name() == "geometry_pose"
    context = dut.CreateDefaultContext()
    for t in (0.0, 0.5, 2.0):
        context.SetTime(t)
        poses = dut.get_output_port().Eval(context)
        assert isinstance(poses, FramePoseVector)
        assert poses.value(frames[0][0]).translation() == pytest.approx([1.0, 0.2 * t, 0.5])
        trunk = poses.value(frames[1][0]).translation()  # the trunk's lowest piece
        assert trunk[:2] == pytest.approx([2.0, 1.0])
    with pytest.raises(DrakeBrakeError, match="has 1 parts, got 2 frames"):
        ObstaclePoses(obstacles=[moving], frame_ids=[[FrameId.get_new_id()] * 2])


def test_the_clearance_sees_the_obstacle_where_it_is_at_its_time(obstacle_clearance):
    """A moving sphere and a moving box (coal's pairs) measure as the same obstacles fixed at
    their pose of that time."""
    motion = walking(times=[0.0, 1.0], offsets=[[0, 0, 0], [0.0, 0.3, -0.2]], profile="linear")
    moving = [
        Sphere(center=[-0.5, -0.3, 0.6], radius=0.1, motion=motion),
        Box(center=[-0.6, 0.2, 0.5], size=[0.2, 0.1, 0.3], motion=motion),
    ]
    w, clearance = obstacle_clearance(moving)
    assert w.moving is not None and len(w.moving.geometry_ids) == 2
    for t in (0.0, 0.4, 1.0, 3.0):
        offset = np.array(moving[0].offset(t))
        fixed = [
            Sphere(center=list(moving[0].center + offset), radius=0.1),
            Box(center=list(moving[1].center + offset), size=[0.2, 0.1, 0.3]),
        ]
        _, oracle = obstacle_clearance(fixed)
        for q in (UPRIGHT, TILT):
            mine = sorted(clearance.pair_distances(q, time=t).values())
            assert mine == pytest.approx(sorted(oracle.pair_distances(q).values()), abs=1e-9)
            assert clearance.distance(q, time=t) == pytest.approx(oracle.distance(q), abs=1e-9)
