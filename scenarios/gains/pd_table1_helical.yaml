# PD gains for the helical trajectory: Table I of the paper ("Helical" column), verbatim.
# Source: paper/000_c43aa421c002ec46.txt, Section III-A, Table I. Signs: magnitudes as printed;
# the sign conventions of the law are in docs/pd.md.
gains:
  kp_x: 0.1200
  kd_x: 0.3004
  kp_y: 0.1000
  kd_y: 0.7000
  kp_z: 193.0297
  kd_z: 120.0335
  kp_phi: 380.8515
  kd_phi: 150.4867
  kp_theta: 400.4488
  kd_theta: 100.0240
  kp_psi: 100.1353
  kd_psi: 280.7893
meta:
  source: paper Table I, helical column
  trajectory: helix
