# Test scenario (tests/scenarios/test_step_by_step.py): AddContact then RemoveContact on a padded
# block under the hanging right hand, StepByStep: each transition waits for "Next state".
robot: jvrc1
timestep: 0.005
StepByStep: true
simulation:
  timestep: 0.001
  control_mode: position
  contact_timeconst: 0.01
environment:
  floor: {type: pads, linear_stiffness: 2.0e4, linear_damping: 500.0, angular_stiffness: 1500.0, angular_damping: 7.0}
  objects:
    Block:
      size: [0.20, 0.20, 0.69]
      position: [0.10, -0.33, 0.345]
      pad: {linear_stiffness: 2.0e4, linear_damping: 500.0, angular_stiffness: 1500.0, angular_damping: 7.0}
      surfaces: {BlockTop: top}
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
states:
  Stand: {base: HalfSitting, completion: {timeout: 1.0}}
  Keep:                          # CoM and torso held (without it the QP lowers the hand by leaning)
    base: MetaTasks
    tasks:
      com: {type: com, weight: 1.0e4, stiffness: 20.0}
      torso: {type: orientation, body: WAIST_R_S, weight: 1000.0, stiffness: 20.0}
  Approach: {base: AddContact, surface: RightHand, env_surface: BlockTop, velocity: 0.02, force: 30.0, distance: 0.08}
  Retreat: {base: RemoveContact, surface: RightHand, unload_velocity: 0.02, velocity: 0.05, distance: 0.03}
  Touch: {base: Parallel, states: [Keep, Approach]}
  Leave: {base: Parallel, states: [Keep, Retreat]}
transitions:                     # StepByStep (the default type)
  - [Stand, OK, Touch]
  - [Touch, OK, Leave]
