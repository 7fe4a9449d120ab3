# Thesis Table 6.2 (robot test): the half-space y < -0.0013 m as the obstacle, joint-space
# feedback (joint damping) braking, constant-inertia prediction, ε = 0.05 m. The thesis' sweep
# over ε (Table 6.3):  drake-brake simulate plane --sweep-threshold 0.05,0.10,0.15
name: plane
description: >-
  Table 6.2: a left-to-right motion through the plane y = -0.0013 m (joint 1 from 2.0 to -0.2 rad
  in 2.5 s, peak 1.65 rad/s; the arm leans forward, the forearm leading). The distance is the
  wrist's and flange's (links 5-7), like the thesis' end-effector distance: the base and shoulder
  stand on the plane.
robot:
  monitored_bodies: [lwr_link_5, lwr_link_6, lwr_link_7]
scene:
  obstacles:
    - !Plane {name: plane, point: [0.0, -0.0013, 0.0], normal: [0.0, 1.0, 0.0], extent: 2.0}
motion:
  initial: [2.0, -0.5, -1.0, 1.2, 0.0, -0.6, 0.0]  # rad
  waypoints:
    - [-0.2, -0.5, -1.0, 1.2, 0.0, -0.6, 0.0]
  durations: [2.5]  # s
braking:
  controller: joint_damping
  # Plain joint feedback, as on the thesis' robot. Held at 1 kHz it is stable on this motion but
  # not where joint axes align (q2, q4, q6 near 0); there the predictor fails and the trigger
  # brakes. oscillation_check makes it stable everywhere.
  smoothing: none
  limit_scale: 0.5
predictor:
  name: constant_inertia
threshold: 0.05  # m
control_period: 0.001  # s
duration: 3.0  # s
visualization:
  camera: [2.0, 0.8, 1.3]  # m
  target: [0.3, 0.0, 0.5]  # m
