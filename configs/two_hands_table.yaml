# yaml-language-server: $schema=./scenario.schema.json
# Four compliant contacts: thesis §4.3.2 scenario (b) (table 4.2) on JVRC-1. CompliantBalance
# starts on the feet; both palms go down onto padded rails on either side (a table-like support
# under the hanging hands), the balance re-captures on the four contacts, and the torso is pushed
# twice, 2 s apart. (Started directly on four contacts, the balance lost the hands within ~1 s:
# the capture is made once the robot stands on its feet, then follows the contact set.)
#   fsm-balance run configs/two_hands_table.yaml
#   fsm-balance run configs/two_hands_table.yaml --set StepByStep=true
robot: jvrc1
timestep: 0.005
simulation:
  timestep: 0.001
  control_mode: position
  noslip_iterations: 10         # no soft-contact creep (see hand_on_table.yaml): registered palms hold
environment:
  # Feet: table 5.3's pads. Table 4.2's feet (RF 3e4/4000/400/60, LF 2.5e4/3000/350/60) tilt by
  # ~0.4 N.m/mrad for a 62 kg robot whose CoM is 0.85 m high (gravity's 0.52 N.m/mrad): JVRC-1
  # stands on them under the rigid QP but CompliantBalance lost it within 1 s of its capture.
  floor: {type: pads, linear_stiffness: 2.0e4, linear_damping: 500.0, angular_stiffness: 1500.0, angular_damping: 7.0}
  objects:                      # padded rails 2 cm under the hanging palms
    LeftRail:
      size: [0.60, 0.16, 0.705]
      position: [0.05, 0.34, 0.3525]
      pad: {linear_stiffness: 1.0e4, linear_damping: 4000.0, angular_stiffness: 90.0, angular_damping: 30.0}   # table 4.2, LH
      surfaces: {LeftRailTop: top}
      contact_timeconst: 0.01   # [s] the palm-rail contact only: palms sit flat, soles stay stiff (see hand_on_table.yaml)
    RightRail:
      size: [0.60, 0.16, 0.705]
      position: [0.05, -0.34, 0.3525]
      pad: {linear_stiffness: 2.0e4, linear_damping: 4000.0, angular_stiffness: 180.0, angular_damping: 30.0}  # table 4.2, RH
      surfaces: {RightRailTop: top}
      contact_timeconst: 0.01   # [s] the palm-rail contact only: palms sit flat, soles stay stiff (see hand_on_table.yaml)
solver:
  posture: {weight: 100.0, stiffness: 10.0}   # arms and waist stay put (see contact_sequence.yaml)
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
perturbations:                  # §4.3.2: a push, then a stronger one 2 s later (0.1 s each, at the torso)
  - {at: 17.0, body: WAIST_R_S, force: [-40.0, 0.0, 0.0], duration: 0.1}
  - {at: 19.0, body: WAIST_R_S, force: [-50.0, 0.0, 0.0], duration: 0.1}
# The persistent compliant balance (fsm_balance/balance/component.py): the Compliant state's config, run
# from the first tick to the last under every state; motion states hand it their CoM targets.
#   --set balance.enabled=false: off (the balance states then run only as states)
balance: {state: Compliant}
states:
  Stand:
    base: HalfSitting
    completion: {timeout: 0.5}
  Wait: {base: Pause, duration: 1.0}
  AddLeft: {base: AddContact, surface: LeftHand, env_surface: LeftRailTop, velocity: 0.03, force: 50.0, distance: 0.10}
  AddRight: {base: AddContact, surface: RightHand, env_surface: RightRailTop, velocity: 0.03, force: 50.0, distance: 0.10}
  Settle: {base: Pause, duration: 2.0}
  Stay: {base: Pause, duration: 6.0}
  Sequence:
    base: Meta
    transitions:
      - [Wait, OK, AddLeft]        # one hand after the other, 2 s apart (two re-captures in successive
      - [AddLeft, OK, Settle]      # ticks, or a second approach right after a re-capture, made the
      - [Settle, OK, AddRight]     # balance lose the hands)
      - [AddRight, OK, Stay]
  Compliant:
    base: CompliantBalance
    # the controller's belief: table 5.2 "Controller" for every contact (configs/compliant_standing.yaml).
    # Given table 4.2's hand values (K_fd 4000 N.s/m, K_tp 90-180 N.m/rad), the balance lost the
    # hands and the robot fell within 1.5 s of the left hand's capture.
    model: {Kfp: 2.5e4, Kfd: 300.0, Ktp: 500.0, Ktd: 1.0}
    W: {force: 0.8, moment: 0.8}
    Q:
      com: {position: 1.0e6, orientation: 3.0e4, velocity: 300.0, angular_velocity: 3000.0}
      contact: {position: 3.0e6, orientation: 1.0e5, velocity: 1.0e5, angular_velocity: 1.0e4}
    P: 1.0
    lqr: discrete
    com_task: {weight: 1.0e4}   # anchors the control robot (see hand_on_table.yaml)
    base_task: {weight: 1.0e4}
    duration: 20.0              # [s] then the FSM is complete (the balance keeps running; headless runs stop 3 s later)
  Balance:
    base: Compliant
  Together:                     # Sequence first: a contact it adds is balanced in the same tick
    base: Parallel
    states: [Sequence, Balance]
transitions:
  - [Stand, OK, Together]
