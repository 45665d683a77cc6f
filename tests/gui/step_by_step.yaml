# The panel tests' scenario: two states, StepByStep, compliant pads. Stand (HalfSitting)
# completes within a second, then waits for the panel's "Next state" to start Balance
# (CompliantBalance, which shows the panel's "Compliant balance" folder).
robot: jvrc1
timestep: 0.005
StepByStep: true
simulation:
  timestep: 0.001
  control_mode: position
environment:
  floor:
    type: pads
    linear_stiffness: 2.0e4
    linear_damping: 500.0
    angular_stiffness: 1500.0
    angular_damping: 7.0
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
states:
  Stand:
    base: HalfSitting
  Balance:
    base: CompliantBalance
    W: {force: 0.8, moment: 0.8}
    reference: {settle_time: 0.2, timeout: 1.0}
init: Stand
transitions:
  - [Stand, OK, Balance]
