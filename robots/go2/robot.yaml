# Unitree Go2 quadruped from the `example-robot-data` wheel (pip install 'fsm-balance[talos]'),
# 16.1 kg (URDF, with the rotors), 12 joints (3 per leg: hip abduction, thigh, calf). No Python:
# fsm_balance/robot/example_robot_data.py reads go2.urdf and the `standing` group_state of go2.srdf.
name: go2
example_robot_data:   # paths in share/example-robot-data
  urdf: robots/go2_description/urdf/go2.urdf
  srdf: robots/go2_description/srdf/go2.srdf
  stance: standing     # hips +-0.068, thighs 0.785, calves -1.44 [rad]: the trunk level, feet under the hips

surfaces:  # frame on `body`; z points into the body (the environment pushes along +z); size [0, 0]: a point contact
  # Feet: the bottom of the rubber foot (foot_convex.stl spans z -0.0229..0.0159 about the
  # <X>_foot frame, a ball of radius ~0.022 m), in a frame level at the standing stance: the foot
  # link is pitched with the calf (thigh + calf = -0.655 rad) and rolled with the hip (+-0.068 rad),
  # so the surface frame is rpy (-+0.068, 0.655, 0) on it, and the point 0.022 m straight below
  # the ball's centre is at R^T (0, 0, -0.022). A point transmits a force and no moment: the QP's
  # wrench has no moment, the MuJoCo collision geom is a small sphere, and the balance's belief
  # of the contact has Ktp = Ktd = 0 (configs/quadruped_standing.yaml).
  FrontLeftFoot:  {body: FL_foot, position: [-0.01337, -0.00149, -0.01741], rpy: [-0.068, 0.655, 0.0], size: [0.0, 0.0]}
  FrontRightFoot: {body: FR_foot, position: [-0.01337, 0.00149, -0.01741], rpy: [0.068, 0.655, 0.0], size: [0.0, 0.0]}
  RearLeftFoot:   {body: RL_foot, position: [-0.01337, -0.00149, -0.01741], rpy: [-0.068, 0.655, 0.0], size: [0.0, 0.0]}
  RearRightFoot:  {body: RR_foot, position: [-0.01337, 0.00149, -0.01741], rpy: [0.068, 0.655, 0.0], size: [0.0, 0.0]}

force_sensors:  # on the foot link owning the collision geom, at the contact point
  FrontLeftFootForceSensor:  {surface: FrontLeftFoot}
  FrontRightFootForceSensor: {surface: FrontRightFoot}
  RearLeftFootForceSensor:   {surface: RearLeftFoot}
  RearRightFootForceSensor:  {surface: RearRightFoot}

imu_body: base     # the trunk, the floating base (the URDF's imu link is fixed on it)
torso_body: base   # the trunk: pushes are applied here
feet: [FrontLeftFoot, FrontRightFoot, RearLeftFoot, RearRightFoot]

# MuJoCo position servos (control_mode: position): kp 200 / kv 5 stand the SRDF stance on a rigid
# floor and on the quadruped_standing pads, no foot lifted (tests/robots/test_go2.py); the calf's
# effort limit is 45.4 N.m, the hip's and thigh's 23.7 N.m.
servo:
  kp: 200.0      # [N.m/rad]
  kv: 5.0        # [N.m.s/rad]
  armature: 0.01 # [kg.m^2] reflected rotor inertia
