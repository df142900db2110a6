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
    # The robot's own sensors (docs/model.md, "Sensors"; docs/ros_interface.md): an IMU with
    # the noise of a Bosch BMI088 and an AS5600-class 12-bit rotor encoder, on; a lab's
    # tracked pose, off. Every noise comes from sensors.seed: the same seed, the same samples.
    sensors:
      seed: 0
      imu:
        enabled: true
        rate: 200.0                      # [Hz]
        accel:                           # BMI088 accelerometer, +-12 g range, 16 bits
          noise_density: 0.0015690640    # 160 ug/sqrt(Hz) [m/s^2/sqrt(Hz)]
          bias_instability: 0.00049033   # 50 ug [m/s^2] (assumed: no data-sheet figure)
          bias_random_walk: 1.0e-5       # [m/s^3/sqrt(Hz)] (assumed)
          bias: {x: 0.03, y: -0.02, z: 0.05}   # [m/s^2], within the +-20 mg offset
        gyro:                            # BMI088 gyroscope, +-500 deg/s range, 16 bits
          noise_density: 0.00024434610   # 0.014 deg/s/sqrt(Hz) [rad/s/sqrt(Hz)]
          bias_instability: 4.8481368e-05   # 10 deg/h [rad/s] (assumed)
          bias_random_walk: 3.0e-7       # [rad/s^2/sqrt(Hz)] (assumed)
          bias: {x: 0.002, y: -0.003, z: 0.001}  # [rad/s], within the +-1 deg/s offset
      encoder:
        enabled: true
        rate: 200.0                      # [Hz]
        counts_per_revolution: 4096      # 12 bits (AS5600-class magnetic encoder)
        angle_noise: 0.0015              # [rad], about one count (assumed)
        speed_window: 0.02               # [s]
      tracked_pose:
        enabled: false
