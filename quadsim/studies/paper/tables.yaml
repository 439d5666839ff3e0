# Values printed in the paper (Ahir, Narayan, Bhandari: "Trajectory-Invariant Nonlinear Model
# Predictive Control for Quadrotor Tracking: Comparison with Optimized PD Control"), Tables IV-VI.
# They are the paper's numbers, shown beside ours and labelled as the paper's; nothing here is
# computed. "No overshoot" (Table IV, NMPC x) is recorded as 0.0.
helical:
  source: "Tables IV and VI"
  nmpc:
    ise: 5.3622
    itae: 2.3714
    axes:
      x: {settling_time_s: 2.52, overshoot_m: 0.0, steady_state_error_m: 0.0017}
      y: {settling_time_s: 3.48, overshoot_m: 0.054677, steady_state_error_m: 0.00291}
      z: {settling_time_s: 3.39, overshoot_m: 0.08065, steady_state_error_m: 0.004}
  pd:
    ise: 11.4109
    itae: 162.3572
    axes:
      x: {settling_time_s: 6.85, overshoot_m: 0.04558, steady_state_error_m: 0.0467}
      y: {settling_time_s: 5.59, overshoot_m: 0.176405, steady_state_error_m: 0.01576}
      z: {settling_time_s: 3.66, overshoot_m: 0.153012, steady_state_error_m: 0.0244}
lissajous:
  source: "Tables V and VI"
  nmpc:
    ise: 3.6948
    itae: 162.6359
    axes:
      x: {settling_time_s: 8.17, overshoot_m: 0.17293, steady_state_error_m: 0.0933}
      y: {settling_time_s: 7.50, overshoot_m: 0.132619, steady_state_error_m: 0.0032}
      z: {settling_time_s: 19.41, overshoot_m: 0.0027, steady_state_error_m: 0.0010}
  pd:
    ise: 864.2550
    itae: 927.3330
    axes:
      x: {settling_time_s: 5.06, overshoot_m: 0.07526, steady_state_error_m: 0.0872584}
      y: {settling_time_s: 11.23, overshoot_m: 0.197442, steady_state_error_m: 0.00576}
      z: {settling_time_s: 21.02, overshoot_m: 0.0050, steady_state_error_m: 0.0011}
