name: hover
description: Take off from the origin to a 1 m hover and hold it; the simplest closed-loop check.
duration_s: 10.0
control_period_s: 0.01
reference:
  kind: hover
  position_w: [0.0, 0.0, 1.0]
  yaw_rad: 0.0
metrics:
  steady_state_window_s: 3.0   # the last 3 s of a 10 s run: after the 1 m climb has settled
plant:
  kind: mujoco
  dt_s: 0.001
  seed: 0
controllers:
  - name: nmpc
    kind: nmpc
    config: {solver: rti}
  - name: pd
    kind: pd
    gains: gains/pd_table1_helical.yaml
