# yaml-language-server: $schema=./scenario.schema.json
# A scripted multi-contact sequence with the balance running throughout: JVRC-1 on padded feet
# puts its left hand on a padded rail, then its right hand on the other, takes the left hand off,
# then the right one, back to two feet. CompliantBalance follows the controller's contact set:
# each change re-captures its reference and recomputes its gain (commands blended over 0.3 s).
# A small push at the torso in each stage.
#   fsm-balance run configs/contact_sequence.yaml
#   fsm-balance run configs/contact_sequence.yaml --set states.Sequence.StepByStep=true   # each step waits for "Next state"
robot: jvrc1
timestep: 0.005
simulation:
  timestep: 0.001
  control_mode: position
  noslip_iterations: 10         # no soft-contact creep (see hand_on_table.yaml): registered palms hold
environment:
  floor: {type: pads, linear_stiffness: 2.0e4, linear_damping: 500.0, angular_stiffness: 1500.0, angular_damping: 7.0}
  objects:                      # padded rails (armrests) 2 cm under the hanging palms, long enough in x
    LeftRail:                   # for the hands to land on them wherever the balance leaves them
      size: [0.60, 0.16, 0.705]
      position: [0.05, 0.34, 0.3525]
      pad: {linear_stiffness: 2.0e4, linear_damping: 500.0, angular_stiffness: 1500.0, angular_damping: 7.0}
      surfaces: {LeftRailTop: top}
      contact_timeconst: 0.01   # [s] the palm-rail contact only: palms sit flat, soles stay stiff (see hand_on_table.yaml)
    RightRail:
      size: [0.60, 0.16, 0.705]
      position: [0.05, -0.34, 0.3525]
      pad: {linear_stiffness: 2.0e4, linear_damping: 500.0, angular_stiffness: 1500.0, angular_damping: 7.0}
      surfaces: {RightRailTop: top}
      contact_timeconst: 0.01   # [s] the palm-rail contact only: palms sit flat, soles stay stiff (see hand_on_table.yaml)
solver:
  # a stiffer posture keeps the free arm and the waist where they are: with the default (10, 1)
  # the QP swings the free arm to move the CoM, and the hand misses its rail
  posture: {weight: 100.0, stiffness: 10.0}
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
perturbations:                  # [s] one per stage (the FSM's timing is deterministic; the test checks the stages)
  - {at: 5.5, body: WAIST_R_S, force: [-40.0, 0.0, 0.0], duration: 0.1}    # feet + left hand
  - {at: 11.5, body: WAIST_R_S, force: [-40.0, 0.0, 0.0], duration: 0.1}   # feet + both hands
  - {at: 19.0, body: WAIST_R_S, force: [-40.0, 0.0, 0.0], duration: 0.1}   # feet + right hand
  - {at: 25.0, body: WAIST_R_S, force: [-40.0, 0.0, 0.0], duration: 0.1}   # feet
# The persistent compliant balance (fsm_balance/balance/component.py): the Balance state's config, run
# from the first tick to the last under every state; motion states hand it their CoM targets.
#   --set balance.enabled=false: off (the balance states then run only as states)
balance: {state: Balance}
states:
  Stand:
    base: HalfSitting
    completion: {timeout: 0.5}
  Balance:                      # the scenario-2 tuning of configs/compliant_standing.yaml, discrete gain
    base: CompliantBalance
    model: {Kfp: 2.5e4, Kfd: 300.0, Ktp: 500.0, Ktd: 1.0}
    W: {force: 0.8, moment: 0.8}
    lqr: discrete
    com_task: {weight: 1.0e4}   # anchors the control robot (see hand_on_table.yaml)
    base_task: {weight: 1.0e4}
    duration: 27.0              # [s] then the FSM is complete (the balance keeps running; headless runs stop 3 s later)
  Wait: {base: Pause, duration: 1.0}
  Dwell: {base: Pause, duration: 3.0}
  AddLeft: {base: AddContact, surface: LeftHand, env_surface: LeftRailTop, velocity: 0.03, force: 50.0, distance: 0.15}
  AddRight: {base: AddContact, surface: RightHand, env_surface: RightRailTop, velocity: 0.03, force: 50.0, distance: 0.15}
  # task weight = the balance's contact tasks: a heavier lift task makes the QP lift the hand with
  # the waist, which presses the other hand down
  RemoveLeft: {base: RemoveContact, surface: LeftHand, distance: 0.12, velocity: 0.05, task: {weight: 1.0e4}}
  RemoveRight: {base: RemoveContact, surface: RightHand, distance: 0.03, velocity: 0.02, task: {weight: 1.0e4}}
  DwellL: {base: Dwell}
  DwellLR: {base: Dwell}
  DwellR:                       # a free arm is held where it was lifted
    base: MetaTasks
    tasks:
      left_arm: {type: posture, joints: [L_SHOULDER_P, L_SHOULDER_R, L_SHOULDER_Y, L_ELBOW_P, L_ELBOW_Y, L_WRIST_R, L_WRIST_Y], weight: 1000.0, stiffness: 10.0, completion: {timeout: 3.0}}
  DwellFeet:
    base: DwellR
    tasks:
      right_arm: {type: posture, joints: [R_SHOULDER_P, R_SHOULDER_R, R_SHOULDER_Y, R_ELBOW_P, R_ELBOW_Y, R_WRIST_R, R_WRIST_Y], weight: 1000.0, stiffness: 10.0}
  Sequence:                     # StepByStep transitions (the default type)
    base: Meta
    transitions:
      - [Wait, OK, AddLeft]
      - [AddLeft, OK, DwellL]
      - [DwellL, OK, AddRight]
      - [AddRight, OK, DwellLR]
      - [DwellLR, OK, RemoveLeft]
      - [RemoveLeft, OK, DwellR]
      - [DwellR, OK, RemoveRight]
      - [RemoveRight, OK, DwellFeet]
  Together:                     # Sequence first: a contact it adds is balanced in the same tick
    base: Parallel
    states: [Sequence, Balance]
transitions:
  - [Stand, OK, Together]
