# PAL Talos from the `example-robot-data` wheel (pip install 'fsm-balance[talos]'), 90.27 kg.
# fsm_balance/robot/example_robot_data.py locates the data (a cmeel share folder, no Python
# module), reads talos_reduced.urdf and the half-sitting stance of talos.srdf. talos_reduced has
# 32 movable joints (legs, torso, head, 7-dof arms, one gripper joint per hand) with the finger
# joints already fixed; the full_v2 variant adds 12 mimic finger joints the QP does not need.
name: talos
example_robot_data:   # paths in share/example-robot-data
  urdf: robots/talos_data/robots/talos_reduced.urdf
  srdf: robots/talos_data/srdf/talos.srdf
  stance: half_sitting   # SRDF group_state

# The two gripper actuators: position-servoed in MuJoCo, fixed in the QP model (30 QP joints).
locked_joints: [gripper_left_joint, gripper_right_joint]

# half_sitting: from talos.srdf; the soles are levelled at start (the SRDF's ankle
# rolls of -1.7 mrad leave them tilted).
level_soles: [LeftFoot, RightFoot]

surfaces:  # frame on `body`; z points into the body (the environment pushes along +z); size = [length along x, width along y] [m]
  # Soles: the flat bottom face of ankle_X_collision.stl (x -0.108..0.097, y ±0.062, z -0.1074..-0.1055)
  # at the URDF sole frame's height (left/right_sole_link, 0.107 m below the ankle); the SRDF's
  # <specificities> give 0.205 x 0.122.
  LeftFoot:  {body: leg_left_6_link, position: [-0.0056, 0.0, -0.107], rpy: [0, 0, 0], size: [0.204, 0.124]}
  RightFoot: {body: leg_right_6_link, position: [-0.0056, 0.0, -0.107], rpy: [0, 0, 0], size: [0.204, 0.124]}
  # Palms: the bottom face of the gripper base (gripper/base_link.STL at z -0.052, x -0.049..0.045,
  # y -0.053..0.048), between the finger roots; z up, into the gripper.
  LeftHand:  {body: gripper_left_base_link, position: [-0.0022, -0.0025, -0.052], rpy: [0, 0, 0], size: [0.093, 0.101]}
  RightHand: {body: gripper_right_base_link, position: [-0.0022, -0.0025, -0.052], rpy: [0, 0, 0], size: [0.093, 0.101]}

force_sensors:  # on the body owning the sole/palm geom (Talos' ankle and wrist F/T), at the surface frame
  LeftFootForceSensor:  {surface: LeftFoot}
  RightFootForceSensor: {surface: RightFoot}
  LeftHandForceSensor:  {surface: LeftHand}
  RightHandForceSensor: {surface: RightHand}

imu_body: base_link        # the floating base (the URDF's imu_link sits on the torso, above two waist joints)
torso_body: torso_2_link   # chest: pushes are applied here
feet: [LeftFoot, RightFoot]

# MuJoCo position servos (control_mode: position), measured standing 10 s on a rigid floor:
# kp 3000 / kv 100 rocks (CoM drift 9 mm after 1 s) and sags 13 mm back (knees 21 mrad under
# ~63 N.m); kv 300 stops the rocking; kp 10000 cuts the sag to 3.4 mm (drift 0.4 mm).
servo:
  kp: 10000.0   # [N.m/rad]
  kv: 300.0     # [N.m.s/rad]
  armature: 0.05  # [kg.m^2] reflected rotor inertia (0.02-0.1 stand alike)
  per_joint:    # light grippers
    gripper_left_joint:  {kp: 20.0, kv: 0.5}
    gripper_right_joint: {kp: 20.0, kv: 0.5}
