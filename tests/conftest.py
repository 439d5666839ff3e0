"""Shared fixtures. Keep this small; put test-specific helpers beside their tests."""

from __future__ import annotations

from collections.abc import Iterator

import mujoco
import pytest

from quadsim.plants import drag


@pytest.fixture(autouse=True)
def _no_leaked_passive_callback() -> Iterator[None]:
    """Fail a test that leaves a MuJoCo passive callback or drag registration behind.

    The callback is process-global: a leak would put one test's drag into every later test's
    physics (and break their model compilation), so clear it either way.
    """
    yield
    leaked_callback = mujoco.get_mjcb_passive()
    leaked_handles = drag.active_count()
    drag.clear()
    assert leaked_callback is None, "test left mjcb_passive installed"
    assert leaked_handles == 0, "test left drag registered"
