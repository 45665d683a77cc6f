# yaml-language-server: $schema=./scenario.schema.json
# JVRC-1 on compliant pads (thesis §5.4.1 scenario 2, table 5.2): HalfSitting, then the
# compliant balance controller, then three pushes at the torso (+x, -x, +y), 3 s apart.
#   fsm-balance run configs/compliant_standing.yaml
#   fsm-balance run configs/compliant_standing.yaml --set states.Balance.base=RigidStabilizer   # rigid-contact baseline
#   fsm-balance run configs/compliant_standing.yaml --set states.Balance.base=Stand   # HalfSitting alone (falls at the +x push)
#   fsm-balance run configs/compliant_standing.yaml --set robot=talos                # Talos (section at the end)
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
perturbations:                  # 0.1 s pushes at the torso (WAIST_R_S centre of mass, 1.25 m above the soles)
  # Single-push limits on these pads, bisected to +-5 N (benchmarks/README.md). HalfSitting alone
  # survives +x 172 N, -x 177 N, +y 163 N, so of these three pushes only +x exceeds it (it falls
  # there). This controller survived +x 195 N, -x 200 N, +y 250 N (with its contact limits on, 25 N
  # ladder: +x 175-200 N, -x 200-225 N, +y 200-225 N).
  - {at: 3.0, body: WAIST_R_S, force: [180.0, 0.0, 0.0], duration: 0.1}
  - {at: 6.0, body: WAIST_R_S, force: [-125.0, 0.0, 0.0], duration: 0.1}
  - {at: 9.0, body: WAIST_R_S, force: [0.0, 160.0, 0.0], duration: 0.1}
# The persistent compliant balance (fsm_balance/balance/component.py): the Compliant state's config, run
# from the first tick to the last under every state; motion states hand it their CoM targets.
#   --set balance.enabled=false: off (the balance states then run only as states)
balance: {state: Compliant}
states:
  Stand:
    base: HalfSitting
  Compliant:
    base: CompliantBalance
    model: {Kfp: 2.5e4, Kfd: 300.0, Ktp: 500.0, Ktd: 1.0}   # the controller's belief (table 5.2, "Controller"), unchanged
    # Tuning (benchmarks/tune_compliant.py; method and numbers in benchmarks/README.md): appendix C's
    # recipe, then coordinate descent on the three pushes (peaks, 3 mm settle time, lifted soles,
    # friction) scored in position and torque mode, then a robustness screen (each gain x2 and /2,
    # W +-0.1, belief x1.5 and /1.5, pushes x0.9 and x1.1: no fall in position mode, and no fall in
    # torque mode at x0.9 / x1 / x1.1). What changed from table 5.2, and why:
    # - contact_feedback: measured (position mode only). x^Δ takes the contact kinematics from the
    #   observed robot. In every comparison this took 5-10 mm off the +x peak. The likely reason:
    #   with the QP robot's kinematics (control), a pushed CoM looks to the model as if the feet were
    #   dragged along (p_c = com + R p_i, so springs stretch and restore), and it reacts too little.
    # - W 0.8/0.8 -> 0.35/0.5: less force feedback. An ankle strategy has to pull the foot moments far
    #   from their reference (CoP to the sole edge), and a large w_t holds them back.
    # - Q_c (3e6, 1e5, 1e5, 1e4) -> (2.7e7, 3.3e4, 1.1e4, 1.5e4): tighter foot positions, feet
    #   freer to rotate against the base (the ankle strategy), much less foot-velocity damping
    #   (q_cdot >= 3e5 fell in every descent), a little more on the foot angular rate.
    # - P 1 -> 0.7, the middle of a stable range: P 0.35 and P 1.4 both stand.
    # - Q_com kept at table 5.2: the higher q_com / q_w the descent liked in position mode make
    #   torque mode jitter and fall at 0.9x the pushes.
    # Result (position, 12 s): peaks 74 / 33 / 51 mm (table 5.2: 80 / 39 / 56), each settled to 3 mm
    # within 1.4 s, no lifted sole (table 5.2: the right sole lifts in the side push). The CoP still
    # reaches the sole edge in every push. With the CoP held at the toe from t = 0, a rigid body
    # still moves >= 40 mm under the +x 180 N push (see the README), so an ankle strategy cannot
    # meet the 2 cm target.
    W: {force: 0.35, moment: 0.5}
    Q:
      com: {position: 1.0e6, orientation: 3.0e4, velocity: 300.0, angular_velocity: 3000.0}
      # position and orientation [x, y, z] (the state's world axes): the soles' height 1.5e7 rather than 2.7e7 and their
      # roll 1e6 rather than 3.3e4, so that a side push moves load between the feet (one sole down,
      # the other up) instead of rolling both soles to their side edges: +y 160 N peaks at 51 mm
      # instead of 60, with no lifted tick, and the clean +y threshold rises from 30-35 to 40-45 N
      # (benchmarks/README.md, "Lateral load transfer"). Height 1e7 lifts the right sole; roll 3e6 takes
      # the clean threshold to 45-50 N but the +y recovery to 2 s.
      contact: {position: [2.7e7, 2.7e7, 1.5e7], orientation: [1.0e6, 3.3e4, 3.3e4], velocity: 1.1e4, angular_velocity: 1.5e4}
    P: 0.7
    lqr: continuous               # discrete (eq. 5.9-5.13) measured ~2 mm worse
    contact_feedback: measured
    # Contact limits inside the law (eq. C.1-C.2, fsm_balance/balance/limits.py) are OFF here: with
    #   --set "states.Compliant.limits={friction: 0.7, cop: true, min_force: 10.0, horizon: [0.1]}"
    # each tick the LQR command is projected so that every sole's predicted wrench (100 ms ahead,
    # from its measured one) keeps f_z >= 10 N, the friction pyramid of mu 0.7 and the CoP inside the
    # sole. Measured on this sequence (with Q_c z 2.7e7): peaks 75 / 34 / 59 mm (without: 74 / 33 / 60), settled within
    # 2.3 / 0.8 / 1.2 s, and a lower single-push limit in +x and +y (benchmarks/README.md, "Contact
    # limits in the law"); in torque mode it falls. Not better yet, so not the default.
  Rigid:                        # the rigid-contact baseline (mc_rtc's LIPM stabilizer family)
    base: RigidStabilizer
  Identify:                     # an identification sway for the online contact estimator (states/excite.py);
    base: Excite                #   not in the transitions: benchmarks/README.md "Online contact estimation"
    amplitude: [0.015, 0.010, 0.0]   # [m] CoM ellipse; at 0.5 Hz the ZMP moves ~1.8x as far
    period: 2.0                 # [s] (1 s with 25 / 15 mm left the robot rocking into the 3 s push: it fell)
    cycles: 1                   # at most; it ramps out once the followed estimates are ready
  Balance:                      # the controller the FSM runs: --set states.Balance.base=Rigid swaps it
    base: Compliant
transitions:
  - [Stand, OK, Balance, Auto]
control_modes:                  # merged when simulation.control_mode matches (after robots:, before --set)
  torque:                       # torque mode: feedback from the measured state only (thesis fig. 3.6)
    states:
      Compliant:                # the tuning study's torque-mode optimum (benchmarks/README.md): table
        Q:                      # 5.2's Q_c, a stiffer CoM block; in position mode it lifts a sole
          com: {position: 1.7e6, orientation: 1.0e4, velocity: 300.0, angular_velocity: 2.7e4}
          contact: {position: 3.0e6, orientation: 1.0e5, velocity: 1.0e5, angular_velocity: 1.0e4}

robots:
  talos:                          # fsm-balance run configs/compliant_standing.yaml --set robot=talos
    # Talos (90.3 kg, soles 0.204 x 0.124, servos kp 1e4) on the same pads, with the JVRC-1 tuning
    # above (P 0.35 / 1.4 change the peaks by <= 3 mm). Single 0.1 s pushes at torso_2_link that
    # HalfSitting alone survives: +x 221 N, -x 186 N, +y 172 N. The controller survives +x 236 N,
    # -x 226 N, +y 260 N. The ideal ankle strategy stops ~273 N in +x (rigid body, CoP at the toe).
    # HalfSitting alone falls in this sequence (at the +y push; at 0.9x the pushes it falls at
    # -x). The controller stands in both control modes at 0.9x and 1x; at 1.1x it falls.
    perturbations:
      - {at: 3.0, body: torso_2_link, force: [215.0, 0.0, 0.0], duration: 0.1}
      - {at: 6.0, body: torso_2_link, force: [-205.0, 0.0, 0.0], duration: 0.1}
      - {at: 9.0, body: torso_2_link, force: [0.0, 215.0, 0.0], duration: 0.1}
    states:
      Compliant:
        # Talos rocks on the pads at ~0.7 Hz, +-4 mm, before the balance starts, so its CoM speed
        # never stays under 0.01 m/s for 0.5 s. The default capture then waits for the 5 s timeout,
        # after the first push. Capture at once instead.
        reference: {settle_time: 0.0}
  g1:                             # fsm-balance run configs/compliant_standing.yaml --set robot=g1
    # Unitree G1 (34.4 kg, CoM 0.67 m up, soles 0.206 x 0.074, servos kp 2000) on the same pads, with
    # the JVRC-1 tuning above. Single 0.1 s pushes at torso_link (t = 3 s, bisected to < 10 N) that
    # HalfSitting alone survives: +x 104, -x 104, +y 147 N (falls at 112 / 112 / 156). The
    # controller survives +x 104, -x 104, +y 169 N (falls at 110 / 110 / 176): in x both hold to
    # the same push, the controller with a smaller peak (72 against 90 mm at +x 104 N).
    # This sequence: the controller stands (native = PlaCo; peaks 63 / 61 / 107 mm, the right sole
    # lifts for 0.9 s in the +y push); HalfSitting alone falls at the -x push. Torque mode, with the
    # G1's own section below: stands, peaks 73 / 81 / 99 mm, the right sole lifted 122 ticks (none settles).
    perturbations:
      - {at: 3.0, body: torso_link, force: [100.0, 0.0, 0.0], duration: 0.1}
      - {at: 6.0, body: torso_link, force: [-100.0, 0.0, 0.0], duration: 0.1}
      - {at: 9.0, body: torso_link, force: [0.0, 160.0, 0.0], duration: 0.1}
    control_modes:                # the G1's own torque-mode tuning, over control_modes.torque above
      torque:
        # With the JVRC-1 torque tuning the G1 chatters at 100 Hz at rest (~89 N tick to tick) and falls
        # at the first push; the discrete gain (eq. 5.10-5.13, the 5 ms period known) removes the chatter.
        states: {Compliant: {lqr: discrete}}
