# yaml-language-server: $schema=../../configs/scenario.schema.json
# configs/half_sitting.yaml with a fallback state; each fault test adds its `faults:` with --set.
robot: jvrc1
timestep: 0.005            # [s] control period
simulation:
  timestep: 0.001          # [s] physics step
  control_mode: position
solver:
  backend: native
  qp_solver: daqp
  fail_hold_ticks: 10      # a failing QP holds the last command 10 ticks (50 ms), then on_fault
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
on_fault: SafeStand
sensor_hold: 0.05          # [s] a bad F/T sample is bridged 50 ms, then on_fault
states:
  Stand:
    base: HalfSitting
  SafeStand:
    base: HalfSitting
init: Stand
transitions: []
