"""CLI sub-commands, one module each (see ``quadsim.cli``)."""
