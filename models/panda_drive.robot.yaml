# drake_brake's defaults for the Franka Emika Panda arm with its drive train (panda_drive.urdf,
# beside this file); see drake_brake/robot.py (RobotDefaults) for what each field means.
base_frame: panda_link0
ee_frame: panda_link8  # the flange, 0.107 m past joint 7's origin
# N·m·s/rad: derived as the LWR's (lwr4plus_drive.robot.yaml), 40 /s times each joint's diagonal
# inertia at the pose below, reflected rotor inertias ρ²·I_r included (time constants near
# 0.025 s): 40·diag M(pose) = 40.3, 79.9, 52.0, 47.0, 9.1, 8.9, 8.3, rounded. The model has no
# viscous joint damping: these are the whole braking damping ũ = −K_d q̇. The smallest eigenvalue
# of M stays above 0.206 kg·m² (the wrist's rotors), so held for dt = 1 ms these gains give
# dt·ρ(M⁻¹K_d) ≤ 0.11 over the joint range (3000 random poses): far inside the bound 2.
damping: [40.0, 80.0, 52.0, 47.0, 9.0, 9.0, 8.0]
# rad: Franka's "ready" pose (0, −π/4, 0, −3π/4, 0, π/2, π/4), flange at (0.31, 0, 0.59) m.
# Joint 4's range is [−3.0718, −0.0698] rad and joint 6's [−0.0175, 3.7525]: 0 is outside both.
pose: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
# The accuracy campaign's sweep (thesis §4.4): every joint over most of its range, kept ≥ 0.3 rad
# inside the limits (joint 4 over [−2.67, −0.47], joint 6 over [0.47, 3.27]) so that braking from
# full speed does not run past them.
sweep_centre: [0.0, 0.0, 0.0, -1.571, 0.0, 1.867, 0.0]
sweep_amplitude: [2.0, 1.2, 2.0, 1.1, 2.0, 1.4, 2.0]
# kg: Franka Emika's rated payload of the Panda (Panda data sheet: payload 3 kg).
rated_payload: 3.0
