# drake_brake's defaults for the KUKA LBR iiwa 14 R820 with its drive train (iiwa14_drive.urdf,
# beside this file); see drake_brake/robot.py (RobotDefaults) for what each field means.
base_frame: iiwa_link_0
ee_frame: iiwa_link_ee  # the flange (the source's tool0), 0.045 m past joint 7's origin
# N·m·s/rad: derived as the LWR's (lwr4plus_drive.robot.yaml), 40 /s times each joint's diagonal
# inertia at the pose below, reflected rotor inertias ρ²·I_r included (time constants near
# 0.025 s): 40·diag M(pose) = 229.2, 285.1, 166.3, 169.0, 53.6, 47.2, 46.5, rounded. They are the
# total damping of the braking torque ũ = −K_d q̇, the joints' own viscous damping (0.5, in the
# model) included. The smallest eigenvalue of M stays above 1.16 kg·m² (the wrist's rotors), so
# held for dt = 1 ms these gains give dt·ρ(M⁻¹K_d) ≤ 0.067 over the joint range (3000 random
# poses): far inside the bound 2.
damping: [229.0, 285.0, 166.0, 169.0, 54.0, 47.0, 47.0]
# rad: upper arm tilted forward, elbow and wrist bent (flange at (0.67, 0, 0.58) m).
pose: [0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0]
# The accuracy campaign's sweep (thesis §4.4): the LWR's (the iiwa has the same position limits on
# joints 1-6, ±2.97/±2.09 rad, joint 7 ±3.05), every joint over most of its range and kept
# ≥ 0.3 rad inside the limits so that braking from full speed does not run past them.
sweep_centre: [0.0, 0.4, 0.0, -1.0, 0.0, 0.6, 0.0]
sweep_amplitude: [2.0, 1.2, 2.0, 0.7, 2.0, 1.1, 2.0]
# kg: KUKA's rated payload of the LBR iiwa 14 R820 ("KUKA Sensitive robotics_LBR iiwa" brochure,
# the source of the model's velocity and effort limits: iiwa_description/README.md).
rated_payload: 14.0
