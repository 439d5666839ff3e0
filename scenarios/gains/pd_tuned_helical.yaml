# PD gains tuned by `quadsim tune-pd helix` (paper Algorithm 1, eq. 12-13).
# Provenance under meta; see docs/pd.md.
gains:
  kp_z: 389.3188627439249
  kp_phi: 118.59275907985975
  kd_z: 85.3458768595148
  kd_phi: 150.6410026727591
  kp_y: 0.10698711322025689
  kp_theta: 180.28839002610326
  kd_y: 0.20724369571490664
  kd_theta: 27.70735694934043
  kp_x: 0.29661796201628404
  kp_psi: 100.1030485979439
  kd_x: 0.20942064773979796
  kd_psi: 281.069858674053
meta:
  trajectory: helix
  trajectory_params:
    radius_m: 3.0
    angular_rate_rad_s: 0.01
    climb_rate_m_s: 0.5
    center_w:
    - 0.0
    - 0.0
    z0_m: 0.0
    phase_rad: 0.0
    yaw_rad: 0.0
  start_gains: pd_table1_helical.yaml
  duration_s: 80.0
  dt_s: 0.01
  weight: 1000.0
  gain_bounds:
  - 0.0
  - 1000.0
  clip_handling: constraint
  max_tilt_rad: null
  objective_start: 13438.443614191183
  objective_tuned: 6213.598351351493
  max_rotor_speed_tuned_rad_s: 1497.5287762907299
  iterations: 39
  optimiser_message: Optimization terminated successfully
