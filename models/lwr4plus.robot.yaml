# drake_brake's defaults for the LWR 4+ model beside this file (lwr4plus.urdf); see
# drake_brake/robot.py (RobotDefaults) for what each field means.
base_frame: lwr_link_0
ee_frame: lwr_flange
# N·m·s/rad: about 40 /s times each joint's diagonal inertia at a typical pose (time constants
# near 0.025 s). Held for a control period dt, plain ũ = −K_d q̇ is stable only while
# dt·ρ(M⁻¹K_d) < 2; where joint axes align (q2, q4, q6 near 0) the LWR's effective inertias drop
# to ~1e-2 kg·m² and these gains reach 5.3 there. With smoothing oscillation_check (the default)
# every modal coordinate that would overshoot zero is brought to rest dead-beat instead, which is
# stable at any gain; with smoothing none, use gains like [12, 100, 1.5, 20, 1, 0.5, 0.01]
# (max 1.13, but ~1.2 s to stop).
damping: [46.0, 76.0, 14.0, 16.0, 0.3, 0.14, 0.0028]
pose: [0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0]
# The accuracy campaign's sweep (thesis §4.4): every joint over most of its range (±2.97/±2.09
# rad), kept ≥ 0.3 rad inside the limits so that braking from full speed does not run past them.
sweep_centre: [0.0, 0.4, 0.0, -1.0, 0.0, 0.6, 0.0]
sweep_amplitude: [2.0, 1.2, 2.0, 0.7, 2.0, 1.1, 2.0]
# kg: KUKA's rated payload of the LWR 4+ (7 kg; the stopping report's 100 % payload).
rated_payload: 7.0
