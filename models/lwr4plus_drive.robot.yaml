# drake_brake's defaults for the LWR 4+ with its drive train (lwr4plus_drive.urdf, beside this
# file); see drake_brake/robot.py (RobotDefaults) for what each field means. Frames, pose and sweep
# are the LWR's (lwr4plus.robot.yaml): the same arm, the same joint names.
base_frame: lwr_link_0
ee_frame: lwr_flange
# N·m·s/rad: re-derived as for the LWR, 40 /s times each joint's diagonal inertia at the pose below
# (time constants near 0.025 s), now with the reflected rotor inertias ρ²·I_r on the diagonal:
# 40·diag M(pose) = 181.4, 211.6, 149.9, 151.5, 53.1, 46.6, 46.5. They are the total damping of the
# braking torque ũ = −K_d q̇, the joint's own viscous damping (0.1–0.2, in the model) included.
# The rotor inertias keep every eigenvalue of M above 1.16 kg·m², so held for dt = 1 ms these gains
# give dt·ρ(M⁻¹K_d) ≤ 0.054 over the joint range (3000 random poses): far inside the bound 2, and
# the plain law (smoothing none) is stable too.
damping: [181.0, 212.0, 150.0, 152.0, 53.0, 47.0, 46.0]
pose: [0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0]
# The accuracy campaign's sweep (thesis §4.4): every joint over most of its range (±2.97/±2.09
# rad), kept ≥ 0.3 rad inside the limits so that braking from full speed does not run past them.
sweep_centre: [0.0, 0.4, 0.0, -1.0, 0.0, 0.6, 0.0]
sweep_amplitude: [2.0, 1.2, 2.0, 0.7, 2.0, 1.1, 2.0]
# kg: KUKA's rated payload of the LWR 4+ (7 kg; the stopping report's 100 % payload).
rated_payload: 7.0
