# yaml-language-server: $schema=./scenario.schema.json
# Unitree Go2 on four point feet on compliant pads: HalfSitting (the SRDF's standing stance), then
# the compliant balance on the 4-contact reduced model (each foot a point: a 3-D force, no moment,
# Ktp = Ktd = 0), pushes at the trunk in x, y and yaw (a torque), then a scripted contact sequence:
# lift the front-left foot (RemoveContact), balance on three, put it back (AddContact).
#   fsm-balance run configs/quadruped_standing.yaml
#   fsm-balance run configs/quadruped_standing.yaml --set states.Balance.base=Stand   # servo-only stance
# Measured (16 s, position mode, with the control_modes.position section): no fall; CoM peaks 99 / 72 /
# 10 mm for the three pushes (none settles to 3 mm within its window); the balance captures 4, then 3
# (7.10 s), then 4 feet (10.49 s, the foot lands on its pad at 33 N); no foot leaves its pad. The
# servo-only stance survives these pushes too: in position mode both reach the rigid-body tipping bound
# of a push at the trunk (benchmarks/README.md, "Unitree Go2"). Torque mode: see control_modes.
robot: go2
timestep: 0.005                 # [s] control period
simulation:
  timestep: 0.001               # [s]
  control_mode: position        # or torque
environment:
  floor:                        # one pad under each foot (6 cm square); a point foot (a sphere) does
    type: pads                  # not feel the pads' angular springs
    linear_stiffness: 5.0e3     # [N/m] ~8 mm under a foot's 40 N
    linear_damping: 100.0       # [N.s/m]
    angular_stiffness: 50.0     # [N.m/rad] holds the pad itself only
    angular_damping: 0.5        # [N.m.s/rad]
contacts:
  - {robot_surface: FrontLeftFoot, env_surface: floor}
  - {robot_surface: FrontRightFoot, env_surface: floor}
  - {robot_surface: RearLeftFoot, env_surface: floor}
  - {robot_surface: RearRightFoot, env_surface: floor}
perturbations:                  # 0.1 s pushes at the trunk (base, its CoM 0.33 m above the feet)
  # Single-push limits, position mode, with noslip (fsm-balance compare, 20 N ladder): this controller
  # and HalfSitting alone both survive +x 180 N (fall at 200) and +y 160 N (fall at 180), at the
  # rigid-body tipping bound (+x 208, +y 159 N: benchmarks/tipping_bound.py). Without noslip the servo-
  # only stance's feet crept off their pads and it fell at +x 160 N. Torque mode: see control_modes.
  - {at: 3.0, body: base, force: [160.0, 0.0, 0.0], duration: 0.1}
  - {at: 5.0, body: base, force: [0.0, 130.0, 0.0], duration: 0.1}
  - {at: 7.0, body: base, force: [0.0, 0.0, 0.0], torque: [0.0, 0.0, 30.0], duration: 0.1}
# The persistent compliant balance (fsm_balance/balance/component.py): the Compliant state's config, run
# from the first tick to the last under every state; motion states hand it their CoM targets.
#   --set balance.enabled=false: off (the balance states then run only as states)
balance: {state: Compliant}
states:
  Stand:
    base: HalfSitting
    completion: {timeout: 0.5}
  Compliant:
    base: CompliantBalance
    # the belief: the pads' linear springs; a point has no angular stiffness
    model: {Kfp: 5.0e3, Kfd: 100.0, Ktp: 0.0, Ktd: 0.0}
    Q:
      # contact rotation: with Ktp = Ktd = 0 it moves no force (isotropic Kfp), so it is left
      # almost free (a small weight keeps the Riccati equation well posed); the task drops the
      # angular inputs (dimWeight 0 on a point contact's rotation rows)
      contact: {orientation: 1.0, angular_velocity: 1.0}
  Balance:                      # the controller the FSM runs: --set states.Balance.base=Stand swaps it
    base: Compliant
  Wait: {base: Pause, duration: 6.0}   # the three pushes
  Dwell: {base: Pause, duration: 2.0}
  # the balance follows the contact set: each change re-captures its reference (3 then 4 feet)
  Lift: {base: RemoveContact, surface: FrontLeftFoot, distance: 0.03, velocity: 0.03, task: {weight: 1.0e4}}
  Land: {base: AddContact, surface: FrontLeftFoot, env_surface: floor, velocity: 0.03, force: 10.0, distance: 0.06,
         cop_admittance: 0.0}         # a point has no CoP to level
  Sequence:
    base: Meta
    transitions:
      - [Wait, OK, Lift, Auto]
      - [Lift, OK, Dwell, Auto]
      - [Dwell, OK, Land, Auto]
    init: Wait
  Together:                     # Sequence first: a contact it adds is balanced in the same tick
    base: Parallel
    states: [Sequence, Balance]
init: Stand
transitions:
  - [Stand, OK, Together, Auto]
control_modes:                  # merged when simulation.control_mode matches (after robots:, before --set)
  position:
    simulation:                 # no soft-contact creep (see hand_on_table.yaml): without it every foot
      noslip_iterations: 10     # slides 10-25 mm a push and ends on the floor beside its 6 cm pad
  torque:                       # (torque mode keeps the creep: with noslip the landing foot misses its pad)
    # fsm-balance run configs/quadruped_standing.yaml --set simulation.control_mode=torque
    # Measured (16 s, one run): no fall, no QP failure; CoM peaks 74 / 68 / 23 mm (+x / +y / yaw);
    # the balance captures 4, then 3 (9.50 s), then 4 feet (15.65 s); lifted ticks 101 / 91 / 85 / 145
    # (FL / FR / RL / RR); no foot leaves its pad. Without this section it falls at 6.1 s, after the +y
    # push. The servo-only stance (--set states.Balance.base=Stand) in torque mode: the +x push
    # topples it (the QP fails at 3.61 s, CoM 274 mm off), without the +x push the +y push does
    # (falls at 5.79 s), and with the yaw push alone its QP fails 35 ms into the push (7.135 s).
    # Past 16 s the trunk keeps yawing (~0.01 rad/s) and the right front foot walks off its pad at ~17 s.
    states:
      Compliant:
        Q:
          # yaw rate 3e4 (roll, pitch 3000): the 30 N.m yaw push slid both front feet off their
          # pads (peak 155 mm) with the default 3000
          com: {angular_velocity: [3000.0, 3000.0, 3.0e4]}
          # the foot-velocity weight: with 1e5 the foot velocity gain is ~sqrt(1e5 / P) = 316 1/s,
          # x 5 ms = 1.6 > 1, and the stance chatters at the control rate's Nyquist frequency
          # (100 Hz, +-12 N per foot, the hips at +-11 N.m of their 23.7), so a push saturates them.
          # 3e4 and 1e4 both stop it (as do P 3 or lqr: discrete).
          contact: {velocity: 3.0e4}
      Lift: {task: {weight: 1.0e5}}   # 1e4 equals the balance's contact task: the unload never ends in 5 s
      Land: {task: {stiffness: 100.0}}   # 400: the light foot bounces on its pad and the approach never ends
      # the FL foot's load goes to its diagonal neighbours: with the CoM on the FR-RL diagonal, FL
      # and RR unload together and the trunk tips about that diagonal. The CoM first moves over the
      # three remaining feet (position mode is left 68 mm behind the feet by the +x push, which is
      # why its lift needs no shift). Settle: the sequence waits out the yaw push (the Wait ends
      # at 6.5 s; with a 0.1 s Settle the yaw peak is 54 mm and the right front foot leaves its pad at 12.5 s).
      Settle: {base: Pause, duration: 1.0}
      Shift:
        base: MetaTasks
        tasks:
          com: {type: com, above: [FrontRightFoot, RearLeftFoot, RearRightFoot], weight: 1.0e4, stiffness: 10.0,
                completion: {timeout: 1.5}}
      Sequence:
        transitions:
          - [Wait, OK, Settle, Auto]
          - [Settle, OK, Shift, Auto]
          - [Shift, OK, Lift, Auto]
          - [Lift, OK, Dwell, Auto]
          - [Dwell, OK, Land, Auto]
