# The paper's Lissajous curve (quintic take-off) under plant mismatch and wind: is the tracking
# "robust without retuning"? Every point is flown by each controller on the same perturbed plant and seed, so
# the summary can pair them. 3 x 3 grid x 3 wind samples x 2 gust seeds = 54 runs per controller
# (docs/sweeps.md gives the measured time; 3.5-4 minutes on 2 cores with the local executor).
# With NMPC in the scenario, compare it with `controllers: [nmpc, pd]` (one NMPC run costs far
# more than a PD run: reduce the grid or use --executor dask on more cores).
name: lissajous_robustness
description: Lissajous curve, mass 0.8-1.2, drag 0.5-2x, wind 0-4 m/s from any direction, gusts.
scenario: lissajous
controllers: [pd_tuned, pd]
overrides:
  plant.wind.gust_std_m_s: [0.3, 0.3, 0.1]   # gusts make the seed matter
  plant.wind.gust_time_constant_s: 2.0
grid:
  plant.mass_scale: {start: 0.8, stop: 1.2, num: 3}
  plant.drag_scale: [0.5, 1.0, 2.0]
random:
  samples: 3
  seed: 2025
  axes:
    wind_speed_m_s: {dist: uniform, low: 0.0, high: 4.0}
    wind_direction_deg: {dist: uniform, low: 0.0, high: 360.0}
seeds: 2
