# Thesis Table 6.1's sphere on the real arm in an imperfect world: the LWR with its drive train
# (reflected rotor inertia, joint damping: models/lwr4plus_drive.urdf), 1 ms of measurement and
# 1 ms of actuation latency (the LWR's bus), encoder quantisation, noise on q and q̇, and a 2 kg
# payload that the safety layer knows only as a range [0, 3] kg. Its bounds are declared here:
# the sensing/actuation latencies it compensates, the payload range it is told of.
# Beyond them (e.g. --scenario-text "truth: {payload: {mass: 4.0}}") the summary warns.
name: sphere_real
description: >-
  Table 6.1's sphere (centre (-0.4, 0, 0.7) m, r 0.1 m) and motion on the drive-train LWR, with
  latency 1 + 1 ticks, encoder resolution 1e-5 rad, noise σ_q 5e-4 rad / σ_v 0.05 rad/s, a 2 kg
  payload 5 cm past the flange known as [0, 3] kg; simultaneous braking + Algorithm 3, ε 0.05 m.
robot:
  model: package://drake_brake_models/lwr4plus_drive.urdf
scene:
  obstacles:
    - !Sphere {name: sphere, center: [-0.4, 0.0, 0.7], radius: 0.1}
motion:
  initial: [-0.7, 0.2, 0.0, -1.2, 0.0, 1.3, 0.0]  # rad
  waypoints:
    - [-1.1, 0.0, 0.0, -1.401, 0.0, 1.539, 0.0]
    - [1.1, 0.0, 0.0, -1.401, 0.0, 1.539, 0.0]
  durations: [1.0, 2.5]  # s
braking:
  controller: simultaneous
  smoothing: oscillation_check
  limit_scale: 0.5
predictor:
  name: varying_inertia
  step: 0.01  # s
  # Simulated time waits for the computation, so the run is the same on any machine. As on the
  # robot, --scenario-text "predictor: {deadline: true}" makes a tick whose prediction and d̂
  # overran the 1 ms period fire (docs/concepts.md, "The deadline").
  deadline: false
threshold: 0.05  # m
control_period: 0.001  # s
duration: 4.0  # s
truth:
  payload: {mass: 2.0, com: [0.0, 0.0, 0.05], inertia: [0.002, 0.002, 0.002]}  # kg, m, kg·m²
known:
  payload_mass: [0.0, 3.0]  # kg
sensing:
  latency_ticks: 1
  position_resolution: 1.0e-5  # rad
  position_noise: 5.0e-4  # rad, σ
  velocity_noise: 0.05  # rad/s, σ
  seed: 1
actuation:
  latency_ticks: 1
visualization:
  camera: [-1.7, 0.9, 1.3]  # m
  target: [-0.2, 0.1, 0.55]  # m
