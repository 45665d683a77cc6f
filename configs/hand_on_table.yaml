# yaml-language-server: $schema=./scenario.schema.json
# Right hand on a padded table: the thesis' multi-contact scenario (§5.4.1 scenario 3, table 5.3)
# on JVRC-1. HalfSitting; the CoM moves 5 cm forward while the right hand reaches over the table
# (MetaTasks); AddContact lowers the palm until the table pushes back; CompliantBalance then runs
# on 3 compliant contacts (feet on pads, hand on the padded table) and the torso is pushed
# backwards.
#   fsm-balance run configs/hand_on_table.yaml
#   fsm-balance run configs/hand_on_table.yaml --set states.Balance.base=Rigid      # rigid-contact stabilizer (feet only)
#   fsm-balance run configs/hand_on_table.yaml --set states.Balance.base=NoBalance  # no balance controller
#   fsm-balance run configs/hand_on_table.yaml --set StepByStep=true               # wait for "Next state" (panel)
#   fsm-balance run configs/hand_on_table.yaml --set robot=talos                   # the robots.talos section below
robot: jvrc1
timestep: 0.005                 # [s] control period
simulation:
  timestep: 0.001               # [s]
  control_mode: position
  # MuJoCo's soft contacts creep well inside the friction cone: standing still, the palm walked
  # 26 mm in 15 s and the soles turned 2 degrees in 30 s, until the palm tipped onto its edge and the
  # robot fell at ~126 s. The noslip post-processing stops it (the robot then stands still to the
  # tenth of a mm; benchmarks/README.md, "The balance under every state").
  noslip_iterations: 10
environment:
  floor:                        # table 5.3, "Real": one pad under each foot
    type: pads
    linear_stiffness: 2.0e4     # [N/m]
    linear_damping: 500.0       # [N.s/m]
    angular_stiffness: 1500.0   # [N.m/rad]
    angular_damping: 7.0        # [N.m.s/rad]
  objects:
    Table:                      # small table in front-right; its pad (table 5.3 again) covers the top
      size: [0.20, 0.30, 0.85]  # [m] top at 0.85 m: the palm lands with the elbow at ~-0.6 rad and
      position: [0.33, -0.15, 0.425]  # every arm joint >= 18 % of its range from its limits
      pad: {linear_stiffness: 2.0e4, linear_damping: 500.0, angular_stiffness: 1500.0, angular_damping: 7.0, thickness: 0.02}
      surfaces: {TableTop: top}   # the pad's rest top face; the palm lands on its centre
      # [s] the palm-table contact's softness (the soles keep MuJoCo's stiff default, 2 physics steps).
      # With the default a palm resting on the pad touches it on one vertex and chatters off it every
      # few ms when dragged (3344 edge ticks); 10 ms lets it sit flat (four contact points, ~0.3 mm
      # penetration at 100 N). That contact is then a spring in series with the pad: the plant's palm
      # tilt stiffness is 213 / 410 N.m/rad (x / y), not the pad's 1500 (benchmarks/contact_oracle.py).
      # Softening every contact instead (simulation.contact_timeconst: 0.01) made the soles' tilt x
      # 630-700 N.m/rad against their pads' 1500.
      contact_timeconst: 0.01
contacts:
  - {robot_surface: LeftFoot, env_surface: floor}
  - {robot_surface: RightFoot, env_surface: floor}
perturbations:                  # backwards at the torso, ~1 s after the balance captured its reference
  - {at: 17.0, body: WAIST_R_S, force: [-90.0, 0.0, 0.0], duration: 0.1}
# The persistent compliant balance (fsm_balance/balance/component.py): the Compliant state's config, run
# from the first tick to the last under every state; motion states hand it their CoM targets.
#   --set balance.enabled=false: off (the balance states then run only as states)
balance: {state: Compliant}
states:
  Stand:
    base: HalfSitting
    completion: {timeout: 1.0}
  # CoM 5 cm forward first. The com task is handed to the persistent balance (its moving
  # reference, the target smoothed so the reference's acceleration does not step). Without the
  # balance (--set balance.enabled=false) the robot on its pads rocks at ~1.2 Hz with little damping
  # under this motion (stiffness 2 was the open-loop setting). Torso and pelvis stay upright (the QP
  # would otherwise reach with the waist, the cheapest joints for the posture task).
  # Timing (issue 9: palm contact within 8 s): the hand goes up during the CoM shift (Lift then
  # only checks it is there), Shift 5, Reach 10 [1/s^2], the hand 5 cm higher than a slow reach
  # needs, the palm 6 cm above the table, approach at 0.05 m/s. Measured (JVRC-1): palm contact at
  # 7.6 s (15.3 s with Shift 3, then Lift 4, Reach 3); real CoM within 8.4 / 1.5 / 7.6 / 10.3 mm of
  # the reference in Shift / Lift / Reach / Touch. A faster shift (7-10) made 100 N +x pushes in it
  # fall; with 5 every one survives (benchmarks/README.md).
  Shift:
    base: MetaTasks
    tasks:
      com: {type: com, above: [LeftFoot, RightFoot], move_com: [0.05, 0.0, 0.0], weight: 1.0e4, stiffness: 5.0, completion: {eval: 0.003}}
      torso: {type: orientation, body: WAIST_R_S, weight: 1000.0, stiffness: 20.0}
      pelvis: {type: orientation, body: PELVIS_S, weight: 1000.0, stiffness: 20.0}
      hand: {type: position, surface: RightHand, position: [0.13, -0.22, 1.02], weight: 5000.0, stiffness: 4.0}
  Hold:                         # the shifted CoM and the upright torso, held while the hand moves
    base: MetaTasks
    tasks:
      com: {type: com, above: [LeftFoot, RightFoot], move_com: [0.05, 0.0, 0.0], weight: 1.0e4, stiffness: 20.0}
      torso: {type: orientation, body: WAIST_R_S, weight: 1000.0, stiffness: 20.0}
      pelvis: {type: orientation, body: PELVIS_S, weight: 1000.0, stiffness: 20.0}
  Lift:                         # hand up in front of the table's edge (a straight path would hit it;
    base: Hold                  # from 0.97 m the fast reach's real palm sags into the table's front edge, -61 N)
    tasks:
      hand: {type: position, surface: RightHand, position: [0.13, -0.22, 1.02], weight: 5000.0, stiffness: 12.0, completion: {eval: 0.04}}
  Reach:                        # palm flat, 6 cm above the table centre (the real palm is ~3 cm lower:
    base: Hold                  # pad preload under the feet and the forward lean)
    tasks:
      hand:
        type: surface_transform
        surface: RightHand
        env_surface: TableTop
        offset_translation: [0.0, 0.0, 0.06]  # [m] TableTop frame
        offset_rotation: [0.0, 0.0, 0.8]      # [rad] fingers turned inwards: wrist yaw far from its limit
        weight: 5000.0
        stiffness: 10.0
        completion: {eval: 0.02}
  Approach:
    base: AddContact
    surface: RightHand
    env_surface: TableTop
    velocity: 0.05              # [m/s]
    force: 120.0                # [N] stop; the hand then settles at ~100 N (16 % of the weight)
    distance: 0.15              # [m]
    timeout: 10.0
  Touch:
    base: Parallel
    states: [Hold, Approach]
  Compliant:
    base: CompliantBalance
    model:                      # table 5.3, "Controller" (all three contacts)
      Kfp: 1.5e4
      Kfd: 400.0
      Ktp: 1000.0
      Ktd: 5.0
      # With estimate: true (off here) the belief also follows the tangential axes: noslip (above) removes
      # the creep that keeps them out by default, and a x5 belief left on them (1e5 N/m) made the gain
      # fall after the push once the palm's tilts had been estimated. restart_margin 0: the palm's CoP
      # crossing the 1 cm validity margin (2.3 cm half-width) does not restart the preload; restarting
      # at each crossing biased its tilt estimates 10-13 % low (benchmarks/README.md, issue 13).
      estimation: {follow: [x, y, z, tilt_x, tilt_y], restart_margin: 0.0}
    # §5.4.1 has 0.95 for both. The moments at 0.8: on the soles' stiff contact (the pad's own tilt
    # stiffness, not the softened contact's ~650 N.m/rad) 0.95 rolled both soles onto their heels
    # for ~0.2 s after the -90 N push (CoP margin 0, 40 / 13 edge ticks); 0.8 keeps them 3.2 / 7.4 mm
    # inside, the peak 11.2 -> 12.1 mm, settled in 0.38 s (0.9 / 0.7: 0 / 12.7 mm; benchmarks/README.md).
    W: {force: 0.95, moment: 0.8}
    # Q: the structure of §5.4.1 (the hand weighted above the feet) on the JVRC-1 tuning of
    # scenario 2 (configs/compliant_standing.yaml). The thesis' absolute values (1e10-1e13 with
    # P = I) are HRP-4/mc_rtc gains: here the continuous design puts closed-loop poles at several
    # hundred rad/s, beyond a 200 Hz loop, and the robot falls at the capture; the discrete design
    # (the thesis' eq. 5.13) is stable with them but no better than this. Hand position and
    # velocity x10, orientation x10 over the feet: without it the hand's force is lost after the push.
    Q:
      com: {position: 1.0e6, orientation: 3.0e4, velocity: 300.0, angular_velocity: 3000.0}
      contact: {position: 3.0e6, orientation: 1.0e5, velocity: 1.0e5, angular_velocity: 1.0e4}
      per_contact:
        RightHand: {position: 3.0e7, orientation: 1.0e6, velocity: 1.0e6, angular_velocity: 1.0e5}
    P: 1.0
    lqr: discrete               # eq. 5.10-5.13: the gain knows the 5 ms period
    # eq. 5.7-5.8 PD tasks: the thesis gives them a low weight; here the posture task makes moving
    # the floating base free in the QP, so with weight 10 the control robot slowly floats away from
    # the real one under the contact tasks (its u winds up; the robot fell after ~100 s). 1e4 (the
    # contact tasks' weight) anchors it: u stays ~0 at rest, no drift over 100 s.
    com_task: {weight: 1.0e4}
    base_task: {weight: 1.0e4}
    # The table's push-back on the palm during Touch as a known external wrench (its normal force; the
    # tangential part is the robot's own bracing): Touch's CoM error 17.4 -> 12.5 mm, the push peak
    # 13.7 -> 11.1 mm, measured on the slow sequence (benchmarks/README.md, "The balance under every state").
    external_wrenches: normal
    duration: 6.0               # [s] then the FSM is complete (the balance keeps running; headless runs stop 3 s later)
  # Identification sways for the online contact estimator (states/excite.py), outside the transitions:
  # Identify before Shift (the soles), IdentifyPalm after Touch (the palm; standing still excites nothing).
  #   --set "transitions=[[Stand, OK, Identify, Auto], [Identify, OK, Shift, Auto], [Shift, OK, Lift], [Lift, OK, Reach],
  #          [Reach, OK, Touch], [Touch, OK, IdentifyPalm, Auto], [IdentifyPalm, OK, Balance, Auto]]"
  Identify:
    base: Excite
  IdentifyPalm:                 # smaller than the soles' 15 / 10 mm: with it a stiff palm belief (x2, x3) rolled
    base: Excite                #   the palm onto its edge mid-sway and its tilt estimates came out 10-12 % low
    amplitude: [0.010, 0.007, 0.0]   # [m]
    cycles: 2
  Rigid:                        # rigid-contact baseline (feet only: the hand stays in the QP as a rigid contact)
    base: RigidStabilizer
  NoBalance:                    # no balance controller: the reach pose held by the QP (rigid contacts)
    base: Hold
  Balance:
    base: Compliant
transitions:                    # StepByStep type (the default): --set StepByStep=true waits for "Next state"
  - [Stand, OK, Shift]
  - [Shift, OK, Lift]
  - [Lift, OK, Reach]
  - [Reach, OK, Touch]
  - [Touch, OK, Balance]
robots:
  talos:                        # PAL Talos (example-robot-data): its body names, its reach, heavier push
    # The persistent balance stays off on Talos here (the CompliantBalance state runs from Balance on,
    # as before): with it on, the -130 N push peaks at 20.0-20.4 mm against 20 mm before (and the
    # external-wrench option peaks at 16 mm but the palm's CoP creeps to its edge by 60 s). Open, issue 9.
    balance: {enabled: false}
    simulation:                 # MuJoCo's soft-contact creep kept: with noslip the palm sticks through
      noslip_iterations: 0      # the -130 N push and lifts off the table (the balance state alone; open)
    environment:
      objects:                  # top 0.85 m: palm at (0.40, -0.30) with the fingers 0.5 rad outwards,
        Table: {position: [0.40, -0.30, 0.425]}   # every arm joint >= 28 % of its range from its limits
    perturbations:
      - {at: 19.0, body: torso_2_link, force: [-130.0, 0.0, 0.0], duration: 0.1}
    states:                     # the slow sequence (palm contact at ~15 s): without the balance the fast
      Shift:                    # one rocks Talos off its pads (falls at 7.0 s)
        tasks:
          com: {stiffness: 3.0}
          hand: {weight: 0.0}   # the hand goes up in Lift, not during the shift
          torso: {body: torso_2_link}
          pelvis: {body: base_link}
      Hold:
        tasks:
          torso: {body: torso_2_link}
          pelvis: {body: base_link}
      Lift:
        tasks:
          hand: {position: [0.22, -0.38, 0.97], stiffness: 4.0, completion: {eval: 0.02}}
      Reach:
        tasks:
          hand: {offset_rotation: [0.0, 0.0, -0.5], offset_translation: [0.0, 0.0, 0.09], stiffness: 3.0, completion: {eval: 0.01}}
      Approach:
        velocity: 0.025
      Compliant:                # §5.4.1's 0.95 on Talos: with JVRC-1's 0.8 its palm lifts after the -130 N push
        W: {moment: 0.95}
  g1:                           # Unitree G1 (example-robot-data, 34.4 kg): its body names, a lower table, a lighter push
    # Measured (native): the palm lands at 7.5 s and holds ~44 N; the CoM stays within 6.9 mm of its
    # reference. The -50 N push (90 N x the mass ratio): peak 6.9 mm (8.7 mm on the slow sequence
    # without the touch's external wrench); NoBalance: 10.1 mm, a 5 mm offset left. The palm tips onto
    # its edge as on JVRC-1. Measured on the slow sequence before the external wrench (native = PlaCo):
    # single -x pushes at 17 s (bisected to < 10 N): the controller survives 120 N with a 0.33 m
    # excursion (falls at 128), NoBalance 146 N (falls at 156). At 104 N the controller peaks at
    # 35 mm and settles in 0.9 s, NoBalance peaks at 37 mm, unsettled. Both lift the palm off the
    # table above ~100 N.
    environment:
      objects:                  # top 0.78 m: palm at (0.22, -0.22) with the fingers forward, every arm
        Table: {size: [0.16, 0.24, 0.78], position: [0.22, -0.22, 0.39]}   # joint >= 24 % of its range from its limits
    perturbations:
      - {at: 17.0, body: torso_link, force: [-50.0, 0.0, 0.0], duration: 0.1}
    states:
      Shift:
        tasks:
          com: {move_com: [0.03, 0.0, 0.0]}   # [m] the soles are 0.206 m long (JVRC-1: 0.252)
          hand: {position: [0.10, -0.24, 0.88]}
          torso: {body: torso_link}
          pelvis: {body: pelvis}
      Hold:
        tasks:
          com: {move_com: [0.03, 0.0, 0.0]}
          torso: {body: torso_link}
          pelvis: {body: pelvis}
      Lift:
        tasks:
          hand: {position: [0.10, -0.24, 0.88]}
      Reach:
        tasks:
          hand: {offset_rotation: [0.0, 0.0, 0.0]}
      Approach:
        force: 65.0             # [N] 120 N x the mass ratio 34.4 / 62.4
