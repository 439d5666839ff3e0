# The paper's Lissajous trajectory (scenarios/lissajous.yaml) with a third controller of our own:
# the geometric SE(3) controller in se3_controller.py, beside the NMPC and the Table I PD.
#   quadsim scenario examples/lissajous_se3.yaml
name: lissajous_se3
description: Lissajous curve, NMPC vs Table I PD vs a user's geometric SE(3) controller (kind python).
duration_s: 80.0
control_period_s: 0.01
paper: lissajous
reference:
  kind: lissajous
  amplitude_x_m: 3.0
  amplitude_y_m: 3.0
  freq_x_rad_s: 0.02
  freq_y_rad_s: 0.01
  altitude_m: 2.0
  takeoff_duration_s: 20.0
plant:
  kind: mujoco
  dt_s: 0.001
  drag: {linear_n_s_m: [0.25, 0.25, 0.25], rotational_nm_s_rad: [0.0, 0.0, 0.0]}
  seed: 0
controllers:
  - name: nmpc
    kind: nmpc
    paper: nmpc
  - name: pd
    kind: pd
    paper: pd
    gains: table1_lissajous        # the shipped Table I gains, by name: no copy needed here
  - name: se3
    kind: python
    class: "se3_controller:SE3Controller"   # se3_controller.py beside this file
    config: {k_x: 6.35, k_v: 5.7, max_tilt_rad: 0.6}
