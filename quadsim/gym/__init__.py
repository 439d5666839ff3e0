"""Gymnasium environment ``quadsim/Tracking-v0`` (needs the ``gym`` extra: ``quadsim[gym]``).

Importing this module registers the environment::

    import gymnasium
    import quadsim.gym  # noqa: F401  (registers quadsim/Tracking-v0)

    env = gymnasium.make("quadsim/Tracking-v0", scenario="helical", action="rotor_speeds")

or, without the import, ``gymnasium.make("quadsim.gym:quadsim/Tracking-v0", ...)``. Gymnasium
1.x reads no entry points, so registration happens here, on import; ``import quadsim`` never
imports gymnasium. Details: docs/gym.md.
"""

from __future__ import annotations

try:
    from gymnasium.envs.registration import register, registry
except ImportError as exc:  # gymnasium is an optional extra
    raise ImportError("quadsim.gym needs gymnasium: pip install 'quadsim[gym]'") from exc

ENV_ID = "quadsim/Tracking-v0"


def register_envs() -> None:
    """Register ``quadsim/Tracking-v0`` with gymnasium (idempotent)."""
    if ENV_ID not in registry:
        register(id=ENV_ID, entry_point="quadsim.gym.env:TrackingEnv")


register_envs()

__all__ = ["ENV_ID", "register_envs"]
