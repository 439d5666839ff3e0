"""Controllers of the paper and the analytic model they predict with; no simulator imports."""
