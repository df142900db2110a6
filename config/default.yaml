# The `default` scenario, the virtual device: the paper's parameter set with k1 = 1e4 N/m
# (a stable rest state, see docs/model.md) and feet of 1 kg with end stops and a floor under
# the body, so that every command the node accepts has a defined motion. The paper's
# massless-feet model is config/massless.yaml.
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
    excitation:       # F1 = amplitude*sin(omega*t + phase) + offset [N]
      model: force    # the ideal generator (the paper's); unbalanced: config/unbalanced.yaml
      x: {amplitude: 100.0, omega: 30.0, phase: 0.0, offset: 0.0}
      y: {amplitude: 100.0, omega: 30.0, phase: 0.0, offset: 0.0}
    allow_unstable: false
    physics_rate: 1000.0
    publish_rate: 100.0
    real_time_factor: 1.0
    publish_clock: true
    command_timeout: 0.5
    max_force: 1000.0
