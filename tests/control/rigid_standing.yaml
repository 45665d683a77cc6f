# Test scenario of the rigid stabilizer and the compare tool (until configs/compliant_standing.yaml
# defines both controllers): HalfSitting, then `Balance`, which is the rigid stabilizer here;
# `--set states.Balance.base=Compliant` swaps in the compliant controller.
robot: jvrc1
timestep: 0.005
simulation:
  timestep: 0.001
  control_mode: position
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
perturbations:
  - {at: 2.0, body: WAIST_R_S, force: [100.0, 0.0, 0.0], duration: 0.1}
states:
  Stand:
    base: HalfSitting
  Compliant:
    base: CompliantBalance
    model: {Kfp: 2.5e4, Kfd: 300.0, Ktp: 500.0, Ktd: 1.0}
    W: {force: 0.8, moment: 0.8}
  Rigid:
    base: RigidStabilizer
  Balance:
    base: Rigid
transitions:
  - [Stand, OK, Balance, Auto]
