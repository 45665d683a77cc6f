# JVRC-1 on compliant pads (thesis §5.4.1 scenario 2, table 5.2): HalfSitting, then the
# compliant balance controller, then three pushes at the torso (+x, -x, +y), 3 s apart.
#   fsm-balance run configs/compliant_standing.yaml
#   fsm-balance run configs/compliant_standing.yaml --set states.Balance.base=Rigid   # rigid-contact baseline
robot: jvrc1
timestep: 0.005                 # [s] control period
simulation:
  timestep: 0.001               # [s]
  control_mode: position        # or torque
environment:
  floor:                        # the real environment (table 5.2, "Real")
    type: pads
    linear_stiffness: 2.0e4     # [N/m]
    linear_damping: 500.0       # [N.s/m]
    angular_stiffness: 1500.0   # [N.m/rad]
    angular_damping: 7.0        # [N.m.s/rad]
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
perturbations:                  # 0.1 s pushes at the torso, each more than HalfSitting alone survives on these pads
  - {at: 3.0, body: WAIST_R_S, force: [180.0, 0.0, 0.0], duration: 0.1}
  - {at: 6.0, body: WAIST_R_S, force: [-125.0, 0.0, 0.0], duration: 0.1}
  - {at: 9.0, body: WAIST_R_S, force: [0.0, 160.0, 0.0], duration: 0.1}
states:
  Stand:
    base: HalfSitting
  Compliant:
    base: CompliantBalance
    model: {Kfp: 2.5e4, Kfd: 300.0, Ktp: 500.0, Ktd: 1.0}   # the controller's belief (table 5.2, "Controller")
    W: {force: 0.8, moment: 0.8}
    Q:
      com: {position: 1.0e6, orientation: 3.0e4, velocity: 300.0, angular_velocity: 3000.0}
      contact: {position: 3.0e6, orientation: 1.0e5, velocity: 1.0e5, angular_velocity: 1.0e4}
    P: 1.0
    lqr: continuous
  Balance:
    base: Compliant
transitions:
  - [Stand, OK, Balance, Auto]
