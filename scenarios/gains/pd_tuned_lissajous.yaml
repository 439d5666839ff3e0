# PD gains tuned by `quadsim tune-pd lissajous` (paper Algorithm 1, eq. 12-13).
# Provenance under meta; see docs/pd.md.
gains:
  kp_z: 1000.0
  kp_phi: 1000.0
  kd_z: 173.38416391855728
  kd_phi: 38.17681592165483
  kp_y: 1.624258066794365
  kp_theta: 1000.0
  kd_y: 0.2742281933712675
  kd_theta: 31.45502598426727
  kp_x: 2.3600708548432596
  kp_psi: 100.24571070100961
  kd_x: 0.2437684360339937
  kd_psi: 281.01747976390226
meta:
  trajectory: lissajous
  trajectory_params:
    amplitude_x_m: 3.0
    amplitude_y_m: 3.0
    freq_x_rad_s: 0.02
    freq_y_rad_s: 0.01
    phase_x_rad: 0.0
    phase_y_rad: 0.0
    z0_m: 0.0
    altitude_m: 2.0
    takeoff_duration_s: 20.0
    yaw_rad: 0.0
  start_gains: pd_table1_lissajous.yaml
  duration_s: 80.0
  dt_s: 0.01
  weight: 1000.0
  gain_bounds:
  - 0.0
  - 1000.0
  clip_handling: constraint
  max_tilt_rad: null
  objective_start: 8.151076952563463
  objective_tuned: 0.1874580445677053
  max_rotor_speed_tuned_rad_s: 1316.541137299629
  iterations: 57
  optimiser_message: Optimization terminated successfully
