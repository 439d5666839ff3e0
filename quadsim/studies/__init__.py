"""Studies built on the bench: the paper's comparison and the NMPC speed benchmark."""
