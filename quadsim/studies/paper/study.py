"""The paper's study in one call: both trajectories, every controller, on each plant.

``run_paper_study`` flies ``scenarios/helical.yaml`` and ``scenarios/lissajous.yaml`` on the
analytic plant (the paper's setting) and on MuJoCo (the validation), plus the wind-and-mismatch
scenario on MuJoCo, and returns every results document. ``quadsim.studies.paper.report``
turns them into ``report.md``; nothing here formats text.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from quadsim.analysis.results import results_document
from quadsim.analysis.run import RunResult
from quadsim.plants.factory import PlantKind
from quadsim.scenario.loading import Scenario, load_scenario
from quadsim.sim.loop import ProgressFn
from quadsim.sim.runner import run_scenario
from quadsim.studies.paper.observer import observer_jobs

STUDIES = ("helical", "lissajous")
TRAJECTORY_OF = {"helical": "helix", "lissajous": "lissajous"}
MISMATCH_SCENARIO = "helical_wind_mismatch"
# The paper's setting first, then the validation plant: the report's column order.
PLANTS = (PlantKind.ANALYTIC.value, PlantKind.MUJOCO.value)


@dataclass(slots=True)
class StudyRun:
    """One scenario flown on one plant."""

    study: str
    plant: str
    scenario: Scenario
    results: list[RunResult]
    doc: dict


@dataclass(slots=True)
class PaperStudy:
    """Everything the report needs."""

    runs: list[StudyRun] = field(default_factory=list)
    tuned_gain_files: dict[str, Path] = field(default_factory=dict)
    tuning_summaries: dict[str, str] = field(default_factory=dict)
    wall_s: float = 0.0
    fidelity: list = field(default_factory=list)  # FidelityRow, see studies/paper/fidelity.py

    def find(self, study: str, plant: str) -> StudyRun | None:
        """The run of ``study`` on ``plant``, if it was flown."""
        return next((r for r in self.runs if r.study == study and r.plant == plant), None)


def tune_pd_gains(out_dir: Path, *, max_iter: int = 100) -> tuple[dict[str, Path], dict[str, str]]:
    """Run ``tune-pd`` for both trajectories from Table I; return gain files and summaries."""
    from controllers.pd.law import load_gains, save_gains
    from controllers.pd.tuning import TuningConfig, summary_text, tune_gains
    from quadsim.scenario.gains import TABLE1_GAINS, shipped_gains
    from quadsim.scenario.trajectories import TRAJECTORIES

    files, summaries = {}, {}
    for study in STUDIES:
        start = shipped_gains()[TABLE1_GAINS[TRAJECTORY_OF[study]]]
        trajectory = TRAJECTORIES[TRAJECTORY_OF[study]]()
        result = tune_gains(trajectory, load_gains(start), config=TuningConfig(max_iter=max_iter))
        path = out_dir / "gains" / f"pd_tuned_{study}.yaml"
        save_gains(
            result.gains,
            path,
            meta={
                "trajectory": TRAJECTORY_OF[study],
                "start": start.name,
                "objective": float(result.final_flown.objective),
            },
        )
        files[study], summaries[study] = path, summary_text(result)
    return files, summaries


def run_paper_study(
    *,
    plants: Sequence[str] = PLANTS,
    tuned_gain_files: dict[str, Path] | None = None,
    include_mismatch: bool = True,
    include_observer: bool = True,
    include_fidelity: bool = True,
    overrides: Sequence[str] = (),
    progress_factory: Callable[[str], ProgressFn | None] | None = None,
) -> PaperStudy:
    """Fly the paper's scenarios.

    Args:
        plants: Which plants to fly the two paper trajectories on.
        tuned_gain_files: Per study, a gain file replacing the shipped ``pd_tuned`` gains.
        include_mismatch: Also fly the wind-and-mismatch scenario on MuJoCo.
        include_observer: Also fly the runs of "With the observer" (``observer.py``).
        include_fidelity: Also fly the plant-fidelity ladder (``fidelity.py``).
        overrides: Extra ``--set`` overrides applied to every scenario (e.g. a shorter duration).
        progress_factory: Per controller progress callbacks.
    """
    started = time.perf_counter()
    study = PaperStudy(tuned_gain_files=dict(tuned_gain_files or {}))
    jobs = [(s, p, s, ()) for s in STUDIES for p in plants]
    if include_mismatch:
        jobs.append(("wind_mismatch", "mujoco", MISMATCH_SCENARIO, ()))
    if include_observer:
        jobs += observer_jobs(STUDIES, plants, include_mismatch)
    for name, plant, scenario_name, extra in jobs:
        sets = [f"plant.kind={plant}", *extra, *overrides]
        gains = study.tuned_gain_files.get(name)
        if gains is not None:
            sets.append(f"controllers.pd_tuned.gains={gains.resolve()}")
        scenario = load_scenario(scenario_name, sets)
        label = (
            (lambda c, n=name, p=plant: progress_factory(f"{n}/{p}/{c}"))
            if progress_factory
            else None
        )
        results = run_scenario(scenario, progress_factory=label)
        doc = results_document(scenario, results)
        study.runs.append(StudyRun(name, plant, scenario, results, doc))
    if include_fidelity:
        from quadsim.studies.paper.fidelity import run_fidelity

        study.fidelity = run_fidelity(overrides=overrides, progress_factory=progress_factory)
    study.wall_s = time.perf_counter() - started
    return study
