"""Plants the controllers fly: the MuJoCo plant, the analytic model re-integrated, their effects."""
