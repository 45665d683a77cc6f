# yaml-language-server: $schema=./scenario.schema.json
# JVRC-1 stands in half-sitting on a rigid floor: the smallest complete scenario.
#   fsm-balance run configs/half_sitting.yaml --headless --duration 10 --summary out.json
robot: jvrc1
timestep: 0.005            # [s] control period
simulation:
  timestep: 0.001          # [s] physics step
  control_mode: position   # QP accelerations integrated into joint references for the servos
solver:
  backend: native          # or placo
  qp_solver: daqp
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
states:
  Stand:
    base: HalfSitting
    completion: {eval: 0.05}
init: Stand
transitions: []
