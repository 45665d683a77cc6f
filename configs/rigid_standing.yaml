# yaml-language-server: $schema=./scenario.schema.json
# JVRC-1 on the rigid floor (thesis §5.4.1 scenario 1, table 5.1): HalfSitting, then the compliant
# balance controller with a stiff belief, then three pushes at the torso (+x, -x, +y), 3 s apart.
#   fsm-balance run configs/rigid_standing.yaml --headless --duration 12 --no-log --summary out.json
#   fsm-balance run configs/rigid_standing.yaml --set states.Balance.base=Stand   # HalfSitting alone
robot: jvrc1
timestep: 0.005                 # [s] control period
simulation:
  timestep: 0.001               # [s]
  control_mode: position        # or torque
environment:
  floor: {type: rigid}
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
perturbations:                  # the pad scenario's pushes, so rigid and compliant floors compare directly.
  # HalfSitting alone survives these on the rigid floor (its single-push limits here: +x 206 N,
  # -x 209 N, +y 280 N, against +x 172, -x 177, +y 163 N on the pads). Pushes above those limits
  # would sit within ~10 % of what any ankle strategy can stop (+x ~230 N: a rigid body with the
  # CoP at the toe from t = 0), which leaves nothing to tune.
  - {at: 3.0, body: WAIST_R_S, force: [180.0, 0.0, 0.0], duration: 0.1}
  - {at: 6.0, body: WAIST_R_S, force: [-125.0, 0.0, 0.0], duration: 0.1}
  - {at: 9.0, body: WAIST_R_S, force: [0.0, 160.0, 0.0], duration: 0.1}
# The persistent compliant balance (fsm_balance/balance/component.py): the Compliant state's config, run
# from the first tick to the last under every state; motion states hand it their CoM targets.
#   --set balance.enabled=false: off (the balance states then run only as states)
balance: {state: Compliant}
states:
  Stand:
    base: HalfSitting
  Compliant:
    base: CompliantBalance
    model: {Kfp: 1.0e5, Kfd: 400.0, Ktp: 5000.0, Ktd: 30.0}   # table 5.1, unchanged
    # Starting point: W 0.95 and the Q of thesis §5.4.1 scenario 1 with P = 1. That setting falls
    # before the first push, in both control modes. Retuned (benchmarks/tune_compliant.py):
    # - P 1 -> 2e4: the thesis' Q with P = 1 asks for far more gain than the kp 2000 servos can
    #   follow. P 1e2 or 1e3 also falls before the first push; P 1e4 to 1e5 stands.
    # - W moment 0.95 -> 0.5: at 0.95 every variant falls at the first push (the moment feedback
    #   holds the CoP at its reference). W force stays at 0.95; 0.85 lifts a sole.
    # - contact_feedback: measured. With the QP robot's kinematics (control) it falls at the first push.
    # - q_comdot 3e8 -> 9e8, q_c 3e11 -> 1e11, q_Rc 3e7 -> 9e7, q_wc 3e8 -> 9e8 (coordinate descent).
    # Result (position): peaks 50 / 18 / 24 mm (HalfSitting alone: 70 / 31 / 30), settled in
    # 1.4 / 0.7 / 0.8 s. The right sole lifts for ~0.25 s in the +y push (HalfSitting alone: 46 ticks).
    # Torque mode does not stand on the rigid floor with any setting tried (see benchmarks/README.md).
    W: {force: 0.95, moment: 0.5}
    Q:
      com: {position: 3.0e10, orientation: 1.0e9, velocity: 9.0e8, angular_velocity: 3.0e6}
      contact: {position: 1.0e11, orientation: 9.0e7, velocity: 1.0e9, angular_velocity: 9.0e8}
    P: 2.0e4
    lqr: continuous
    contact_feedback: measured
  Rigid:                        # the rigid-contact baseline: --set states.Balance.base=Rigid
    base: RigidStabilizer
  Balance:
    base: Compliant
transitions:
  - [Stand, OK, Balance, Auto]
