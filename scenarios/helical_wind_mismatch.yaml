name: helical_wind_mismatch
description: The paper's helix on MuJoCo with 15 % extra mass, 10 % extra inertia, 50 % extra drag, 30 ms motor lag, gusty wind and sensor noise.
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
  noise: {pos_m: 0.005, vel_m_s: 0.01, euler_rad: 0.002, omega_rad_s: 0.01}
  seed: 1
controllers:
  - name: nmpc
    kind: nmpc
    paper: nmpc
    config:
      solver: rti              # real-time iteration (default); "ipopt" = converged reference
  - name: pd
    kind: pd
    paper: pd                  # Table I gains: the paper's "optimized PD"
    gains: gains/pd_table1_helical.yaml
  - name: pd_tuned             # measured: diverges at t = 2.35 s (tilt > 1.4 rad): the re-tuned
    kind: pd                   # gains are aggressive and do not tolerate the 30 ms motor lag, so
    gains: gains/pd_tuned_helical.yaml  # this scenario exits 1; kept as the honest result
