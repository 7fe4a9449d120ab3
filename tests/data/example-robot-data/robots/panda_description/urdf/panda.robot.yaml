# A user's defaults file for example-robot-data's unedited panda.urdf (beside it): all that
# drake_brake needs to run that model (docs/arms.md, "Your own arm").
base_frame: panda_link0
ee_frame: panda_link8  # the flange
# The gripper's fingers (panda_finger_joint2 follows joint 1 by <mimic>): welded, closed.
locked_joints: {panda_finger_joint1: 0.0, panda_finger_joint2: 0.0}
# rad: Franka's "ready" pose; joint 4's range is [−3.0718, −0.0698] rad, joint 6's
# [−0.0175, 3.7525]: 0 is outside both.
pose: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
rated_payload: 3.0  # kg, Franka Emika's data sheet
