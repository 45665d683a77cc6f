# yaml-language-server: $schema=./scenario.schema.json
# JVRC-1 on the thesis' soft feet (table 4.1): HalfSitting, then the compliant balance controller,
# then three pushes at the torso (+x, -x, +y), 3 s apart. The controller believes the pads 20 %
# softer and 10 % less damped than they are (thesis §4.3.1, "reduced values").
#   fsm-balance run configs/soft_standing.yaml
#   fsm-balance compare configs/soft_standing.yaml --criterion fall   # Compliant vs Rigid, survived push per direction
#   fsm-balance run configs/soft_standing.yaml --set states.Balance.base=Rigid   # rigid-contact baseline
robot: jvrc1
timestep: 0.005                 # [s] control period
simulation:
  timestep: 0.001               # [s]
  control_mode: position        # or torque
environment:
  floor:                        # the real feet (table 4.1, both feet)
    type: pads
    linear_stiffness: 3.0e4     # [N/m]
    linear_damping: 1000.0      # [N.s/m]
    angular_stiffness: 400.0    # [N.m/rad]
    angular_damping: 15.0       # [N.m.s/rad]
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
perturbations:                  # 0.1 s pushes at the torso (WAIST_R_S), compliant_standing's pushes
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
    model: {Kfp: 2.4e4, Kfd: 900.0, Ktp: 320.0, Ktd: 13.5}   # belief: table 4.1 with -20 % stiffness, -10 % damping
    # W, Q, P and contact feedback: compliant_standing.yaml's tuning before its lateral Q_c (soles'
    # height 1.5e7, roll 1e6): on these feet that change lowers the y survival from 250-255 to
    # 225-230 N, so it is not taken here. Contact limits off, as there (with them the y survival
    # drops by 25-50 N, benchmarks/README.md).
    W: {force: 0.35, moment: 0.5}
    Q:
      com: {position: 1.0e6, orientation: 3.0e4, velocity: 300.0, angular_velocity: 3000.0}
      contact: {position: 2.7e7, orientation: 3.3e4, velocity: 1.1e4, angular_velocity: 1.5e4}
    P: 0.7
    lqr: continuous
    contact_feedback: measured
  Rigid:                        # the rigid-contact baseline (mc_rtc's LIPM stabilizer family)
    base: RigidStabilizer
  Balance:                      # the controller the FSM runs: --set states.Balance.base=Rigid swaps it
    base: Compliant
transitions:
  - [Stand, OK, Balance, Auto]
