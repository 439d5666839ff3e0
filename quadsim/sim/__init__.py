"""The closed loop: ``simulate`` a controller on a plant into a ``Log``; run whole scenarios."""
