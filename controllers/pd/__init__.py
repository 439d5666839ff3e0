"""The paper's cascaded PD (eq. 3-11, Table I): the control law, gain files and the tuner."""
