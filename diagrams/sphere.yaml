# Thesis Table 6.1 (real-time simulation) on the real arm: the LWR with its drive train (reflected
# rotor inertia, joint damping: models/lwr4plus_drive.urdf), a sphere in the arm's path,
# simultaneous braking with Algorithm 3 (oscillation_check), threshold ε = 0.05 m, varying-inertia
# prediction. Constant inertia: drake-brake simulate sphere --scenario-text "predictor: {name:
# constant_inertia}" (or diagrams/sphere_constant.yaml). Without braking, the same motion runs
# through the sphere: drake-brake simulate sphere --scenario-text "braking_enabled: false".
# The motion is chosen for the thesis' regime, not for a result: joints 1, 2 and 4 peak at 90 % of
# their velocity limits together (2 and 4 change M), in one minimum-jerk segment whose straight
# joint-space line puts the flange on the sphere's centre at 70 % of the segment, so that the
# flange reaches ε + r of the centre (s = 0.58) just after the speed peak (s = 0.5) and the
# trigger fires near it.
# This motion on the data-sheet arm (no drive train: much shorter stops, docs/thesis.md):
#   --scenario-text "robot: {model: package://drake_brake_models/lwr4plus.urdf}"
# The sphere on the data-sheet arm with joint 1 alone: diagrams/README.md.
name: sphere
description: >-
  Table 6.1: sphere centre (-0.4, 0, 0.7) m, radius 0.1 m, on the drive-train LWR. One 1.2 s
  reach from rest: joint 1 from -0.774 to 0.332 rad, joint 2 from -0.867 to 0.239 rad, joint 4
  from -0.633 to -1.92 rad (each peaking at 90 % of its velocity limit: 1.73, 1.73, 2.01 rad/s);
  the flange passes through the sphere's centre at t = 0.84 s, moving down and across.
robot:
  model: package://drake_brake_models/lwr4plus_drive.urdf
scene:
  obstacles:
    - !Sphere {name: sphere, center: [-0.4, 0.0, 0.7], radius: 0.1}
motion:
  # rad. Start at rest, upper arm tilted back (flange at (0.24, -0.24, 1.00) m); at 70 % of the
  # segment the flange is at the sphere's centre; end with the upper arm forward and the elbow
  # folded (flange at (-0.39, -0.14, 0.40) m).
  initial: [-0.774, -0.867, 0.0, -0.633, 0.0, 1.0, 0.0]
  waypoints:
    - [0.332, 0.239, 0.0, -1.92, 0.0, 1.0, 0.0]
  durations: [1.2]  # s
braking:
  controller: simultaneous
  smoothing: oscillation_check
  limit_scale: 0.5
predictor:
  name: varying_inertia
  step: 0.01  # s
threshold: 0.05  # m
control_period: 0.001  # s
duration: 2.0  # s
visualization:
  camera: [-1.2, 0.9, 1.1]  # m
  target: [-0.2, 0.1, 0.55]  # m
