# Thesis Table 6.1 with the constant-inertia prediction (section 6.3.1); otherwise the same as
# sphere.yaml (tests/test_scenario.py checks that they differ only in the predictor).
name: sphere_constant
description: >-
  Table 6.1: sphere centre (-0.4, 0, 0.7) m, radius 0.1 m; the flange sweeps through its centre
  (joint 1 from -1.1 to 1.1 rad in 2.5 s, peak 1.65 rad/s) after a 1 s move to the start pose.
scene:
  obstacles:
    - !Sphere {name: sphere, center: [-0.4, 0.0, 0.7], radius: 0.1}
motion:
  # rad. The start pose, then the sweep: at joint 1 = 0 the flange is at the sphere's centre.
  initial: [-0.7, 0.2, 0.0, -1.2, 0.0, 1.3, 0.0]
  waypoints:
    - [-1.1, 0.0, 0.0, -1.401, 0.0, 1.539, 0.0]
    - [1.1, 0.0, 0.0, -1.401, 0.0, 1.539, 0.0]
  durations: [1.0, 2.5]  # s
braking:
  controller: simultaneous
  smoothing: oscillation_check
  limit_scale: 0.5
predictor:
  name: constant_inertia
  step: 0.01  # s
threshold: 0.05  # m
control_period: 0.001  # s
duration: 4.0  # s
visualization:
  camera: [-1.2, 0.9, 1.1]  # m
  target: [-0.2, 0.1, 0.55]  # m
