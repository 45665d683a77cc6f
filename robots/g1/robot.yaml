# Unitree G1 (29 dof + Dex3 hands) from the `example-robot-data` wheel (pip install 'fsm-balance[talos]'),
# 34.39 kg, ~1.32 m. No Python: fsm_balance/robot/example_robot_data.py reads the URDF.
# g1_description ships two URDFs with the same 29 body joints (legs 2x6, waist 3, arms 2x7):
# g1_29dof_rev_1_0 ends each arm in a rubber mitten (rounded, no flat face, no collision geometry);
# g1_29dof_with_hand_rev_1_0 adds the Dex3 hands (7 finger joints each) whose palm has a flat side,
# the face a planar palm contact needs. The fingers are locked, so the QP sees the same 29 joints.
name: g1
example_robot_data:   # paths in share/example-robot-data; the package has no G1 SRDF (stance below)
  urdf: robots/g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf

# Dex3 fingers: position-servoed (straight, at 0) in MuJoCo, fixed in the QP model (29 QP joints).
locked_joints: [left_hand_thumb_0_joint, left_hand_thumb_1_joint, left_hand_thumb_2_joint,
                left_hand_middle_0_joint, left_hand_middle_1_joint, left_hand_index_0_joint, left_hand_index_1_joint,
                right_hand_thumb_0_joint, right_hand_thumb_1_joint, right_hand_thumb_2_joint,
                right_hand_middle_0_joint, right_hand_middle_1_joint, right_hand_index_0_joint, right_hand_index_1_joint]

# [rad] Knees bent (CoM 0.666 m above the soles, 7 mm behind their centre before standing_q centres
# it; the pelvis 0.757 m up), arms a little forward and out, elbows half bent. Joints absent (waist,
# hip roll/yaw, wrists) are 0; the ankles are then solved so the soles are flat (level_soles).
half_sitting:
  left_hip_pitch_joint: -0.312
  left_knee_joint: 0.669
  left_ankle_pitch_joint: -0.363
  right_hip_pitch_joint: -0.312
  right_knee_joint: 0.669
  right_ankle_pitch_joint: -0.363
  left_shoulder_pitch_joint: 0.2
  left_shoulder_roll_joint: 0.2
  left_elbow_joint: 0.9
  right_shoulder_pitch_joint: 0.2
  right_shoulder_roll_joint: -0.2
  right_elbow_joint: 0.9
level_soles: [LeftFoot, RightFoot]

surfaces:  # frame on `body`; z points into the body (the environment pushes along +z); size = [length along x, width along y] [m]
  # Soles: the flat bottom face of X_ankle_roll_link.STL (z -0.0354; x -0.0649..0.1414, y +-0.0368).
  # The URDF's four collision spheres (x -0.05..0.12, y +-0.025..0.03) sit 0.5 mm higher inside it.
  LeftFoot:  {body: left_ankle_roll_link, position: [0.0383, 0.0, -0.0354], rpy: [0, 0, 0], size: [0.206, 0.074]}
  RightFoot: {body: right_ankle_roll_link, position: [0.0383, 0.0, -0.0354], rpy: [0, 0, 0], size: [0.206, 0.074]}
  # Palms: the inner side of X_hand_palm_link.STL, the side the fingers close towards (left -y,
  # right +y, at |y| 0.0204); the part within 3 mm of that plane spans x 0..0.069, z +-0.037.
  # Surface x along the hand (to the fingers), z into the palm.
  LeftHand:  {body: left_hand_palm_link, position: [0.0345, -0.0204, 0.0], rpy: [-1.5707963267948966, 0, 0], size: [0.069, 0.074]}
  RightHand: {body: right_hand_palm_link, position: [0.0345, 0.0204, 0.0], rpy: [1.5707963267948966, 0, 0], size: [0.069, 0.074]}

force_sensors:  # on the body owning the sole/palm geom, at the surface frame
  LeftFootForceSensor:  {surface: LeftFoot}
  RightFootForceSensor: {surface: RightFoot}
  LeftHandForceSensor:  {surface: LeftHand}
  RightHandForceSensor: {surface: RightHand}

imu_body: pelvis        # the floating base (imu_in_pelvis is fixed on it; imu_in_torso sits above the waist joints)
torso_body: torso_link  # chest, above the three waist joints: pushes are applied here
feet: [LeftFoot, RightFoot]

# MuJoCo position servos (control_mode: position), measured standing 10 s (HalfSitting): on a
# rigid floor kp 2000 / kv 100 sags 0.13 mm (CoM drift 7 um); on the compliant_standing pads
# 0.15 mm, no rocking, no lifted sole. kp 1000 / kv 50 also stands (pads: 0.27 mm).
servo:
  kp: 2000.0    # [N.m/rad]
  kv: 100.0     # [N.m.s/rad]
  armature: 0.05  # [kg.m^2] reflected rotor inertia
  per_joint:    # light Dex3 fingers (effort limits 1.4-2.45 N.m)
    left_hand_thumb_0_joint:   {kp: 20.0, kv: 0.5}
    left_hand_thumb_1_joint:   {kp: 20.0, kv: 0.5}
    left_hand_thumb_2_joint:   {kp: 20.0, kv: 0.5}
    left_hand_middle_0_joint:  {kp: 20.0, kv: 0.5}
    left_hand_middle_1_joint:  {kp: 20.0, kv: 0.5}
    left_hand_index_0_joint:   {kp: 20.0, kv: 0.5}
    left_hand_index_1_joint:   {kp: 20.0, kv: 0.5}
    right_hand_thumb_0_joint:  {kp: 20.0, kv: 0.5}
    right_hand_thumb_1_joint:  {kp: 20.0, kv: 0.5}
    right_hand_thumb_2_joint:  {kp: 20.0, kv: 0.5}
    right_hand_middle_0_joint: {kp: 20.0, kv: 0.5}
    right_hand_middle_1_joint: {kp: 20.0, kv: 0.5}
    right_hand_index_0_joint:  {kp: 20.0, kv: 0.5}
    right_hand_index_1_joint:  {kp: 20.0, kv: 0.5}
