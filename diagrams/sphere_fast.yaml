# A demanding case on the real arm (the drive-train LWR, models/lwr4plus_drive.urdf): a fast
# overhead-to-forward-down reach (joints 2 and 4 at ~90 % / ~84 % of their velocity limits) with a
# sphere (r 0.1 m) where the flange passes at near-peak speed (~2 m/s, faster than in sphere.yaml).
# Braking fights gravity on the loaded shoulder and elbow as the arm reaches down, and the arm's
# configuration changes during the ~0.2 s stop.
# Other predictors: --scenario-text "predictor: {name: constant_inertia}" (or exact).
# Unguarded (collides): drake-brake simulate sphere_fast --scenario-text "braking_enabled: false"
# The data-sheet arm (no drive train, much shorter stops; docs/thesis.md):
#   --scenario-text "robot: {model: package://drake_brake_models/lwr4plus.urdf}"
name: sphere_fast
description: >-
  On the drive-train LWR, a fast reach in the x-z plane from a raised pose over the top, forward
  and down to table height (joint 2 from -0.4 to 1.1 rad, joint 4 from 0.3 to -1.3 rad in
  1.6 s; peaks 1.76 and 1.88 rad/s, 92 % and 84 % of the limits). Sphere centre (-0.67, 0, 0.73) m, radius 0.1 m: the flange path
  point at 58 % of the motion (t = 0.93 s). Simultaneous braking + Algorithm 3, ε 0.05 m.
robot:
  model: package://drake_brake_models/lwr4plus_drive.urdf
scene:
  obstacles:
    - !Sphere {name: sphere, center: [-0.67, 0.0, 0.73], radius: 0.1}
motion:
  # rad. Start at rest: upper arm tilted back, forearm raised (flange at (0.42, 0, 1.05) m).
  initial: [0.0, -0.4, 0.0, 0.3, 0.0, 0.5, 0.0]
  # End: upper arm forward, elbow folded, flange at (-0.64, 0, 0.13) m (table height).
  waypoints:
    - [0.0, 1.1, 0.0, -1.3, 0.0, 0.5, 0.0]
  durations: [1.6]  # s
braking:
  controller: simultaneous
  smoothing: oscillation_check
  limit_scale: 0.5
predictor:
  name: varying_inertia
  step: 0.01  # s
threshold: 0.05  # m
control_period: 0.001  # s
duration: 2.5  # s
visualization:
  camera: [-0.2, 2.2, 0.9]  # m, looking at the x-z plane of the motion from +y
  target: [-0.2, 0.0, 0.6]  # m
