# Table 6.1's experiment (a sphere in the arm's path, real-time simulation) on the KUKA iiwa14 with
# its drive train (models/iiwa14_drive.urdf): simultaneous braking with Algorithm 3
# (oscillation_check), threshold ε = 0.05 m, varying-inertia prediction. Without braking, the
# same motion runs through the sphere: --scenario-text "braking_enabled: false".
# The motion follows sphere.yaml's rule, not a result: joints 1, 2 and 4 peak at 90 % of their
# velocity limits together (2 and 4 change M), in one minimum-jerk segment whose straight
# joint-space line puts the flange on the sphere's centre (rounded to the centimetre) at 70 % of
# the segment, so that the flange reaches ε + r of the centre just after the speed peak.
name: iiwa14_sphere
description: >-
  A sphere of radius 0.1 m at (0.60, 0, 0.72) m in the path of the drive-train iiwa14. One 1.2 s
  reach from rest: joint 1 from -0.6 to 0.255 rad, joint 2 from -0.3 to 0.555 rad, joint 4 from
  -0.6 to -1.354 rad (each peaking at 90 % of its velocity limit: 1.34, 1.34, 1.18 rad/s); the
  flange passes through the sphere's centre at t = 0.73 s, moving forward and down.
robot:
  model: package://drake_brake_models/iiwa14_drive.urdf
scene:
  obstacles:
    - !Sphere {name: sphere, center: [0.60, 0.0, 0.72], radius: 0.1}
motion:
  # rad. Start at rest, upright with the elbow a little bent (flange at (0.10, -0.07, 1.18) m);
  # end leaning forward with the elbow folded (flange at (0.61, 0.16, 0.46) m).
  initial: [-0.6, -0.3, 0.0, -0.6, 0.0, 1.0, 0.0]
  waypoints:
    - [0.2545, 0.5545, 0.0, -1.3539, 0.0, 1.0, 0.0]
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
  camera: [1.6, -1.4, 1.3]  # m
  target: [0.35, 0.0, 0.7]  # m
