# A user's defaults file for example-robot-data's unedited ur5_robot.urdf (beside it). The URDF
# welds itself to the world (its world_joint): no base_frame needed.
ee_frame: tool0  # the flange
pose: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]  # rad, a common working pose
rated_payload: 5.0  # kg, Universal Robots' UR5 data sheet
