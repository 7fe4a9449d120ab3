# Thesis Fig. 5.3: a person carrying a coffee cup walks into the planned path of the arm while it
# moves. The drive-train LWR (as sphere.yaml) sweeps joint 1 across the front of the
# cell, the arm stretched out at chest height (flange 0.66 m from joint 1's axis, 0.75 m high);
# joint 1 peaks at 89 % of its velocity limit (1.70 of 1.92 rad/s). The person (scene/person.py:
# DIN 33402-2 50th-percentile man) walks towards the robot at ISO 13855's 1.6 m/s from 2.6 m
# away and stops at 0.75 m from joint 1's axis, inside the sweep (its trunk 0.61 m from the axis,
# the arm sweeps out to 0.72 m), then reaches forward with the cup. The geometry is chosen so that
# the person stands in the arm's path before the arm gets there, not for a result.
# Unguarded: drake-brake simulate coffee --scenario-text "braking_enabled: false".
# The trajectory known to the safety layer: --scenario-text "scene: {moving_mode: known}".
name: coffee
description: >-
  Fig. 5.3: a person with a coffee cup walks at 1.6 m/s into the path of the drive-train LWR
  sweeping joint 1 from -1.5 to 1.5 rad in 3.3 s (arm stretched out at chest height), stops
  at 0.75 m from the robot's axis at t = 1.31 s and reaches forward with the cup.
robot:
  model: package://drake_brake_models/lwr4plus_drive.urdf
scene:
  moving_mode: bounded  # only the person's pose now and their speed bound are known
  obstacles:
    - !Person
      name: person
      position: [-2.6, 0.0]  # m, on the floor: 2.6 m in front of the robot, facing it (+x)
      heading: 0.0  # rad
      reach_times: [1.4, 2.4]  # s: the cup reaches forward once the person stands
      reach_angle: 0.9  # rad
      motion:
        times: [0.15, 1.30625]  # s: 1.85 m at 1.6 m/s
        offsets: [[0.0, 0.0, 0.0], [1.85, 0.0, 0.0]]  # m
        profile: linear  # a steady walk, then standing
        speed_bound: 1.6  # m/s, ISO 13855's walking speed (the reach comes after, at ≤ 0.92 m/s)
motion:
  # rad: the arm stretched out towards +y (joint 1 at -1.5), swept across to -y.
  initial: [-1.5, 0.6, 0.0, -0.6, 0.0, 0.8, 0.0]
  waypoints:
    - [1.5, 0.6, 0.0, -0.6, 0.0, 0.8, 0.0]
  durations: [3.3]  # s
braking:
  controller: simultaneous
  smoothing: oscillation_check
  limit_scale: 0.5
predictor:
  name: varying_inertia
  step: 0.01  # s
threshold: 0.05  # m
control_period: 0.001  # s
duration: 4.0  # s
settle: 1.5  # s: the run goes on while the person walks and reaches
visualization:
  camera: [-0.6, -2.6, 1.9]  # m
  target: [-0.6, 0.0, 0.8]  # m
