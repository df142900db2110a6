# The `unbalanced` scenario: the default device driven by a pair of counter-rotating
# unbalanced rotors instead of the ideal force generator (docs/model.md, "The exciter").
# Where the numbers come from (a sizing, not one part's datasheet):
# - unbalance: the pair gives the paper generator's force at its frequency, 2*m*e*w^2 =
#   141 N at 30 rad/s along 45 deg (the paper's 100 N per axis, in phase): m*e = 0.0786 kg*m
#   per rotor, e.g. a 1.57 kg eccentric segment at 50 mm (its mass is part of m1);
# - motor: the class of a 24 V, ~100 W brushed DC gear motor with a speed loop: the rotor's
#   own inertia m*e^2 ~ 4e-3 kg*m^2 plus the gear's gives a speed time constant of order
#   0.1 s; ~570 rpm output (60 rad/s); ~2 N*m peak torque on that inertia: 400 rad/s^2.
# The rotors start at rest and spin up to `speed`; the sim takes rotor speed commands on
# `commands` (docs/ros_interface.md).
/**/vibro_sim:  # any namespace (e.g. /robot1/vibro_sim)
  ros__parameters:
    m1: 30.0          # body mass [kg]
    foot_mass: 1.0    # feet of mass: the device default (docs/model.md) [kg]
    k1: 10000.0       # leg 1 (A-D) stiffness [N/m]; the paper's 0 has no stable rest state
    k2: 30000.0       # leg 2 (B-D) stiffness [N/m]
    c1: 0.0           # leg 1 damping [N*s/m]
    c2: 50.0          # leg 2 damping [N*s/m]
    mu_s: 0.6         # static friction [-]
    mu_k: 0.5         # kinetic friction [-]
    l_db0: 0.2        # leg 2 rest length [m]
    phi10: 0.7853981633974483   # leg 2 rest angle, pi/4 [rad]
    phi20: 1.5707963267948966   # leg 1 rest angle, pi/2 [rad]
    g: 9.81
    stop_min_ratio: 0.5     # end stops: each leg within [0.5, 1.5] x its rest length [-]
    stop_max_ratio: 1.5
    stop_stiffness: 10000000.0  # end-stop spring [N/m] (unilateral, never pulls)
    stop_damping: 200.0     # end-stop damper [N*s/m]
    body_clearance: 0.06    # body bottom above the floor at rest [m] (< hinge height 0.1414 m)
    ground_stiffness: 10000000.0  # floor under the body: compliant contact [N/m]
    ground_damping: 5000.0  # [N*s/m]; friction mu_s / mu_k as for the feet
    excitation:
      model: unbalanced   # the rotors below drive the body (x, y: unused)
      x: {amplitude: 100.0, omega: 30.0, phase: 0.0, offset: 0.0}
      y: {amplitude: 100.0, omega: 30.0, phase: 0.0, offset: 0.0}
      unbalanced:
        rotors: 2               # a counter-rotating pair: a force along `direction`
        unbalance: 0.0786       # m*e of each rotor [kg*m]
        direction: 0.7853981633974483   # the force's line, 45 deg up from forward [rad]
        time_constant: 0.15     # the motor's speed time constant [s]
        max_speed: 60.0         # largest speed command [rad/s]
        max_acceleration: 400.0 # [rad/s^2]
        speed: 30.0             # speed command at the start [rad/s]
    allow_unstable: false
    physics_rate: 1000.0
    publish_rate: 100.0
    real_time_factor: 1.0
    publish_clock: true
    command_timeout: 0.5
    max_force: 1000.0
