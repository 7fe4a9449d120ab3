# Table 6.1's experiment (a sphere in the arm's path, real-time simulation) on the Franka Panda
# with its drive train (models/panda_drive.urdf): simultaneous braking with Algorithm 3
# (oscillation_check), threshold ε = 0.05 m, varying-inertia prediction. Without braking, the
# same motion runs through the sphere: --scenario-text "braking_enabled: false".
# The motion follows sphere.yaml's rule, not a result: joints 1, 2 and 4 peak at 90 % of their
# velocity limits together (2 and 4 change M), in one minimum-jerk segment whose straight
# joint-space line puts the flange on the sphere's centre (rounded to the centimetre) at 70 % of
# the segment, so that the flange reaches ε + r of the centre just after the speed peak. Along it
# gravity takes at most 35 % of joint 2's torque limit: braking has the other 15 % of it at
# limit_scale 0.5, and the heavier joints' reflected inertia is small (0.21-0.61 kg·m²).
name: panda_sphere
description: >-
  A sphere of radius 0.1 m at (0.50, 0.14, 0.64) m in the path of the drive-train Panda. One 1.2 s
  reach from rest: joint 1 from -0.6 to 0.653 rad, joint 2 from -1.0 to 0.253 rad, joint 4 from
  -0.8 to -2.053 rad (each peaking at 90 % of its velocity limit, 1.96 rad/s); the flange passes
  through the sphere's centre at t = 0.73 s, moving forward and down.
robot:
  model: package://drake_brake_models/panda_drive.urdf
scene:
  obstacles:
    - !Sphere {name: sphere, center: [0.50, 0.14, 0.64], radius: 0.1}
motion:
  # rad. Start at rest, upper arm tilted back (flange at (-0.24, 0.17, 1.04) m); end leaning
  # forward with the elbow folded (flange at (0.40, 0.30, 0.28) m). Joints 6 and 7 held at the
  # ready pose's values (joint 6's range is [-0.0175, 3.7525] rad).
  initial: [-0.6, -1.0, 0.0, -0.8, 0.0, 1.6, 0.785]
  waypoints:
    - [0.6528, 0.2528, 0.0, -2.0528, 0.0, 1.6, 0.785]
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
  camera: [1.4, -1.2, 1.2]  # m
  target: [0.3, 0.1, 0.6]  # m
