# Test scenario (tests/scenarios/test_contact_switch.py): CompliantBalance balances JVRC-1 on its
# feet (pads), then AddContact lowers the right hand onto a padded block placed just under it; the
# contact set changes while the balance runs, which re-captures its reference and recomputes its
# gain. The test checks that the commands stay continuous across that switch.
robot: jvrc1
# the FSM's posture reset at every transition (mc_rtc's ResetPostures) steps q̈ by itself (~0.4
# rad/s² here, 25x a tick's change): off, so that what is measured is the balance's switch
ResetPostures: false
timestep: 0.005
simulation:
  timestep: 0.001
  control_mode: position
  contact_timeconst: 0.01
environment:
  floor: {type: pads, linear_stiffness: 2.0e4, linear_damping: 500.0, angular_stiffness: 1500.0, angular_damping: 7.0}
  objects:
    Block:                       # top 4 cm under the hanging palm
      size: [0.20, 0.20, 0.69]
      position: [0.10, -0.33, 0.345]
      pad: {linear_stiffness: 2.0e4, linear_damping: 500.0, angular_stiffness: 1500.0, angular_damping: 7.0}
      surfaces: {BlockTop: top}
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
states:
  Stand:
    base: HalfSitting
    completion: {timeout: 0.5}
  Balance:
    base: CompliantBalance
    model: {Kfp: 2.5e4, Kfd: 300.0, Ktp: 500.0, Ktd: 1.0}
    W: {force: 0.8, moment: 0.8}
    lqr: discrete
  Wait:
    base: Pause
    duration: 1.0
  Touch:
    base: AddContact
    surface: RightHand
    env_surface: BlockTop
    velocity: 0.03
    force: 30.0
    distance: 0.08
  Hold:
    base: Pause
    duration: 100.0
  Steps:                         # AddContact ends (its approach task goes) once the contact is in
    base: Meta
    transitions:
      - [Wait, OK, Touch, Auto]
      - [Touch, OK, Hold, Auto]
  Together:
    base: Parallel
    states: [Steps, Balance]         # Steps first: a contact it adds is balanced in the same tick
transitions:
  - [Stand, OK, Together, Auto]
