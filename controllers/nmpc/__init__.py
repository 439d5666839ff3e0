"""The paper's fixed-weight NMPC (eq. 14-19, Table II): configuration, OCP and two solvers."""
