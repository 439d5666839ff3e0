# The paper's helical climb under plant mismatch and wind: is the NMPC's tracking "robust
# without retuning", and how does the Table I PD compare on the same perturbed plant and seed?
# 3 x 2 grid x 2 wind samples x 2 gust seeds = 24 runs per controller; docs/sweeps.md gives the
# measured wall time on 2 cores with the local executor.
name: helical_robustness
description: Helical climb, mass 0.8-1.2, drag 0.5-2x, wind 0-4 m/s from any direction, gusts.
scenario: helical
controllers: [nmpc, pd]
overrides:
  plant.wind.gust_std_m_s: [0.3, 0.3, 0.1]   # gusts make the seed matter
  plant.wind.gust_time_constant_s: 2.0
grid:
  plant.mass_scale: {start: 0.8, stop: 1.2, num: 3}
  plant.drag_scale: [0.5, 2.0]
random:
  samples: 2
  seed: 2024
  axes:
    wind_speed_m_s: {dist: uniform, low: 0.0, high: 4.0}
    wind_direction_deg: {dist: uniform, low: 0.0, high: 360.0}
seeds: 2
