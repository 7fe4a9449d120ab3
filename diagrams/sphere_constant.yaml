# Thesis Table 6.1 with the constant-inertia prediction (section 6.3.1) on the drive-train LWR;
# otherwise the same as sphere.yaml (tests/test_scenario.py checks that they differ only in the
# predictor; sphere.yaml says why its motion is what it is).
name: sphere_constant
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
  name: constant_inertia
  step: 0.01  # s
threshold: 0.05  # m
control_period: 0.001  # s
duration: 2.0  # s
visualization:
  camera: [-1.2, 0.9, 1.1]  # m
  target: [-0.2, 0.1, 0.55]  # m
