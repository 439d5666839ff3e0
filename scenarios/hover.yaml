name: hover
description: Take off from the origin to a 1 m hover and hold it; the simplest closed-loop check.
duration_s: 10.0
control_period_s: 0.01
reference:
  kind: hover
  position_w: [0.0, 0.0, 1.0]
  yaw_rad: 0.0
plant:
  kind: mujoco
  dt_s: 0.001
  seed: 0
controllers:
  - name: pd
    kind: pd
    gains: gains/pd_table1_helical.yaml
