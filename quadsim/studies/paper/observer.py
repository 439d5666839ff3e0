"""``quadsim paper``, section "With the observer": Algorithm 2 with the EKF in the loop.

Two comparisons, both against the bench's original loop (true state handed to the controllers):

- Table VI's runs (helix and Lissajous, each plant) flown again with ``plant.sensors`` on and
  ``estimator.kind: ekf`` for every controller;
- the wind-and-mismatch helix: ``helical_wind_mismatch`` (true state plus noise) against
  ``helical_wind_mismatch_observer`` (EKF for everyone, plus the offset-free NMPC variants).

``observer_jobs`` tells the study what to fly; ``observer_section`` writes the markdown. The ISE
is also split at ``SPLIT_S`` (the initial 3 m approach to the helix against steady tracking),
because the two parts rank the controllers differently.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from quadsim.analysis.metrics import ise, position_error


class PaperStudy(Protocol):
    """What this section reads of ``quadsim.studies.paper.study.PaperStudy``.

    ``study`` imports this module, so the study is described here rather than imported.
    """

    runs: list[Any]

    def find(self, study: str, plant: str) -> Any:
        """The run of ``study`` on ``plant``, if it was flown."""
        ...


EKF_SETS = ("plant.sensors.enabled=true", "estimator.kind=ekf")
OBSERVER_SCENARIO = "helical_wind_mismatch_observer"
OBSERVER_STUDY = "wind_mismatch_observer"
SPLIT_S = 10.0


def observer_jobs(
    studies: Sequence[str], plants: Sequence[str], include_mismatch: bool
) -> list[tuple[str, str, str, tuple[str, ...]]]:
    """(study name, plant, scenario, extra overrides) of every run this section needs."""
    jobs = [(f"{s}_ekf", p, s, EKF_SETS) for s in studies for p in plants]
    if include_mismatch:
        jobs.append((OBSERVER_STUDY, "mujoco", OBSERVER_SCENARIO, ()))
    return jobs


def _f(value: Any) -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "-"
    return f"{value:.4g}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def _split(result: Any) -> tuple[float, float]:
    """ISE before and after ``SPLIT_S``."""
    log = result.log
    e, t = position_error(log), log.t_s
    early, late = t <= SPLIT_S, t >= SPLIT_S
    return (
        ise(t[early], e[early]) if early.sum() > 1 else float("nan"),
        ise(t[late], e[late]) if late.sum() > 1 else float("nan"),
    )


def _estimation_cells(entry: dict) -> list[str]:
    est = entry["metrics"].get("estimation") or {}
    return [_f(est.get("pos_rmse_m")), _f(est.get("vel_rmse_m_s")), _f(est.get("att_rmse_rad"))]


def _table_vi_rows(study: PaperStudy) -> list[list[str]]:
    rows = []
    for run in study.runs:
        if not run.study.endswith("_ekf"):
            continue
        base = study.find(run.study.removesuffix("_ekf"), run.plant)
        for result in run.results:
            name = result.spec.name
            entry = run.doc["controllers"][name]
            ref = base.doc["controllers"].get(name) if base else None
            truth = ref["metrics"]["ise"] if ref else None
            ours = entry["metrics"]["ise"]
            change = f"{100 * (ours / truth - 1):+.0f} %" if truth else "-"
            rows.append(
                [run.study.removesuffix("_ekf"), run.plant, name, entry["status"], _f(truth)]
                + [_f(ours), change, *_estimation_cells(entry)]
            )
    return rows


def _mismatch_rows(study: PaperStudy) -> list[list[str]]:
    rows = []
    for label, run in (
        ("truth + noise", study.find("wind_mismatch", "mujoco")),
        ("EKF", study.find(OBSERVER_STUDY, "mujoco")),
    ):
        if run is None:
            continue
        for result in run.results:
            entry = run.doc["controllers"][result.spec.name]
            early, late = _split(result)
            rows.append(
                [label, result.spec.name, entry["status"], _f(entry["metrics"]["ise"])]
                + [_f(early), _f(late), *_estimation_cells(entry)]
            )
    return rows


def observer_section(study: PaperStudy) -> str:
    """The markdown of "With the observer" (empty when no observer run was flown)."""
    vi, mismatch = _table_vi_rows(study), _mismatch_rows(study)
    if not vi and not mismatch:
        return ""
    est = ["pos RMSE (m)", "vel RMSE (m/s)", "att RMSE (rad)"]
    parts = [
        "Algorithm 2 as written: every controller flies on the EKF's estimate from an IMU and "
        "a motion-capture tracker (`docs/estimation.md`), against the true state handed over "
        "directly. RMSE columns: estimate minus truth.",
    ]
    if vi:
        parts += [
            "",
            "Table VI's runs with the EKF:",
            "",
            _table(
                ["trajectory", "plant", "controller", "status", "ISE truth", "ISE EKF", "change"]
                + est,
                vi,
            ),
        ]
    if mismatch:
        parts += [
            "",
            "Wind and mismatch, with and without the observer and offset-free action (ISE split "
            f"at t = {SPLIT_S:g} s: the approach to the helix from 3 m away, then tracking):",
            "",
            _table(
                ["loop", "controller", "status", "ISE", f"ISE 0-{SPLIT_S:g} s"]
                + [f"ISE {SPLIT_S:g} s-end", *est],
                mismatch,
            ),
        ]
    return "\n".join(parts)
