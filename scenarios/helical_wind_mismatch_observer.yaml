name: helical_wind_mismatch_observer
description: helical_wind_mismatch's plant (mass +15 %, inertia +10 %, drag +50 %, 30 ms motor lag, gusty wind) with an IMU and a motion-capture tracker; every controller flies on the EKF's estimate; the offset-free NMPC also uses its force estimate.
duration_s: 80.0
control_period_s: 0.01
paper: helical                 # the paper's values are shown for reference only: it had none of this
reference:
  kind: helix
  radius_m: 3.0
  angular_rate_rad_s: 0.01
  climb_rate_m_s: 0.5
plant:
  kind: mujoco
  dt_s: 0.001
  mass_scale: 1.15
  inertia_scale: 1.10
  drag_scale: 1.5
  motor_time_constant_s: 0.03
  wind:
    mean_w: [2.0, 1.0, 0.0]      # m/s, world frame
    gust_std_m_s: [0.8, 0.8, 0.3]
    gust_time_constant_s: 2.0
  sensors:
    enabled: true              # BMI088-class IMU at 500 Hz, tracker at 200 Hz 5 ms late (defaults)
  seed: 1
estimator:
  kind: ekf                    # for every controller below (docs/estimation.md)
  config:
    estimate_force: true
controllers:
  - name: nmpc                 # the paper's NMPC on the estimate (force estimate unused)
    kind: nmpc
    paper: nmpc
  - name: nmpc_offset_free     # same weights; prediction includes the estimated force
    kind: nmpc
    config:
      offset_free: true
  - name: pd
    kind: pd
    paper: pd                  # Table I gains: the paper's "optimized PD"
    gains: gains/pd_table1_helical.yaml
  - name: nmpc_offset_free_lag   # offset-free and actuator-aware (nominal 30 ms lag, 4 thrust states)
    kind: nmpc
    config:
      offset_free: true
      actuator_time_constant_s: 0.03
thresholds:
  # CI guards, each an upper bound: measured on MuJoCo (this file as shipped, 2026-12-15) ->
  # limit = measured + 5 % (regression margin; the runs are deterministic to round-off).
  # Target of issue 12 (nmpc_offset_free below the Table I PD) NOT met: 83.35 vs 48.43; the
  # 3 m approach in the first 10 s is 77.0 of it (docs/estimation.md, "Results").
  nmpc.ise: 79.9                          # measured 76.10 m^2 s
  nmpc_offset_free.ise: 87.5              # measured 83.35
  pd.ise: 50.9                            # measured 48.43
  nmpc_offset_free_lag.ise: 18.6          # measured 17.68
  nmpc_offset_free.estimation.pos_rmse_m: 0.00072   # measured 0.000678 m
  nmpc_offset_free.estimation.vel_rmse_m_s: 0.0109  # measured 0.01033 m/s
