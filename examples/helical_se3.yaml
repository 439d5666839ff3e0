# The paper's helical trajectory (scenarios/helical.yaml) with a third controller of our own:
# the geometric SE(3) controller in se3_controller.py, beside the NMPC and the Table I PD.
#   quadsim scenario examples/helical_se3.yaml
name: helical_se3
description: Helical climb, NMPC vs Table I PD vs a user's geometric SE(3) controller (kind python).
duration_s: 80.0
control_period_s: 0.01
paper: helical
reference:
  kind: helix
  radius_m: 3.0
  angular_rate_rad_s: 0.01
  climb_rate_m_s: 0.5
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
    gains: table1_helical        # the shipped Table I gains, by name: no copy needed here
  - name: se3
    kind: python
    class: "se3_controller:SE3Controller"   # se3_controller.py beside this file
    config: {k_x: 6.35, k_v: 5.7, max_tilt_rad: 0.6}
