# Thesis Table 6.2 (robot test) on the real arm (the drive-train LWR, models/lwr4plus_drive.urdf):
# the half-space y < -0.0013 m as the obstacle, joint-space feedback (joint damping) braking,
# constant-inertia prediction, ε = 0.05 m. The thesis' sweep over ε (Table 6.3):
#   drake-brake simulate plane --sweep-threshold 0.05,0.10,0.15
# The thesis' plane was the real robot; the same with sphere_real's sensing and actuation (1 + 1
# ticks of latency, encoder, noise; no payload):
#   --scenario-text "{sensing: {latency_ticks: 1, position_resolution: 1.0e-5,
#     position_noise: 5.0e-4, velocity_noise: 0.05, seed: 1}, actuation: {latency_ticks: 1}}"
# The motion is chosen for the thesis' regime, as in sphere.yaml: the left-to-right sweep of
# joint 1 with the upper arm rising (joint 2) and the elbow folding (joint 4), all three peaking
# at 90 % of their velocity limits in one minimum-jerk segment; the wrist crosses the plane at
# 70 % of it, so that it enters the ε bands (0.15/0.10/0.05 m at s = 0.57/0.62/0.66) just
# after the speed peak (s = 0.5).
# The data-sheet arm and a joint-1-only sweep (docs/thesis.md, the model):
#   --scenario-text "{robot: {model: package://drake_brake_models/lwr4plus.urdf},
#     motion: {initial: [2.0, -0.5, -1.0, 1.2, 0.0, -0.6, 0.0],
#     waypoints: [[-0.2, -0.5, -1.0, 1.2, 0.0, -0.6, 0.0]], durations: [2.5]}, duration: 3.0}"
name: plane
description: >-
  Table 6.2 on the drive-train LWR: a left-to-right motion through the plane y = -0.0013 m in
  1.2 s (joint 1 from 1.513 to 0.407 rad, joint 2 from -1.274 to -0.168 rad, joint 4 from 0.299
  to 1.586 rad, each peaking at 90 % of its velocity limit: the upper arm rises from its lean
  while the elbow folds; the wrist from y = 0.80 m to -0.23 m). The distance is the wrist's and
  flange's (links 5-7), like the thesis' end-effector distance: the base and shoulder stand on
  the plane.
robot:
  model: package://drake_brake_models/lwr4plus_drive.urdf
  monitored_bodies: [lwr_link_5, lwr_link_6, lwr_link_7]
scene:
  obstacles:
    - !Plane {name: plane, point: [0.0, -0.0013, 0.0], normal: [0.0, 1.0, 0.0], extent: 2.0}
motion:
  initial: [1.513, -1.274, -1.0, 0.299, 0.0, -0.6, 0.0]  # rad
  waypoints:
    - [0.407, -0.168, -1.0, 1.586, 0.0, -0.6, 0.0]
  durations: [1.2]  # s
braking:
  controller: joint_damping
  # Plain joint feedback, as on the thesis' robot. On the drive-train arm the rotor inertias keep
  # it stable held at 1 kHz over the whole joint range (models/lwr4plus_drive.robot.yaml); on the
  # data-sheet arm it is not where joint axes align (q2, q4, q6 near 0), and oscillation_check is
  # what makes it stable there.
  smoothing: none
  limit_scale: 0.5
predictor:
  name: constant_inertia
threshold: 0.05  # m
control_period: 0.001  # s
duration: 2.0  # s
visualization:
  camera: [2.0, 0.8, 1.3]  # m
  target: [0.3, 0.0, 0.5]  # m
