name: helical_full_physics
description: "The paper's helical climb (Section IV-A), NMPC vs Table I PD, on MuJoCo with its own physics: spinning rotors, rotor aerodynamics, floor and ground effect."
duration_s: 80.0
control_period_s: 0.01
paper: helical
initial_state:
  pos_w: [0.0, 0.0, 0.0]        # the paper's x0 = 0: the reference starts 3 m away in x
reference:
  kind: helix
  radius_m: 3.0
  angular_rate_rad_s: 0.01      # as printed; covers 0.8 rad in 80 s (docs/paper-deviations.md #5)
  climb_rate_m_s: 0.5
  center_w: [0.0, 0.0]
  z0_m: 0.0
  phase_rad: 0.0
  yaw_rad: 0.0
plant:
  kind: mujoco
  dt_s: 0.001
  drag: {linear_n_s_m: [0.25, 0.25, 0.25], rotational_nm_s_rad: [0.0, 0.0, 0.0]}
  seed: 0
  # MuJoCo-only physics that the controllers' model lacks (docs/plant.md):
  motor_time_constant_s: 0.02   # motor speed-loop time constant (PX4 x500: 12.5 ms up, 25 ms down); at 0.03 pd_tuned diverges even on the rigid plant
  rotors: {enabled: true}       # rotor bodies on hinges: thrust and drag torque from the simulated speed
  rotor_aero: {enabled: true}   # rotor drag and inflow at each hub (half the nominal 0.25 N s/m)
  ground: {enabled: true}       # floor at take-off, ground effect; touching down later = crash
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
  - name: pd_tuned
    kind: pd
    gains: gains/pd_tuned_helical.yaml
thresholds:
  # CI guards, each an upper bound: measured on MuJoCo with rotors, rotor aero and ground
  # (this file as shipped, 2026-12-15) -> limit = measured + 5 % (regression margin; the runs
  # are deterministic to round-off).
  nmpc.ise: 6.04                # measured 5.7509 m^2 s
  nmpc.itae: 51.1               # measured 48.62 m s^2
  nmpc.rmse_m: 0.283            # measured 0.2691 m
  nmpc.solver.failures: 0       # measured 0
  nmpc.saturation_time_s: 0.05  # measured 0.0 s
  pd.ise: 14.4                  # measured 13.731 m^2 s
  pd.itae: 109                  # measured 103.81 m s^2
  pd_tuned.ise: 7.07            # measured 6.7303 m^2 s
  pd_tuned.itae: 48.9           # measured 46.576 m s^2
