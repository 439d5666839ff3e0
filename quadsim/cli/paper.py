"""``quadsim paper``: re-run the paper's study and write ``report.md`` with everything beside it."""

from __future__ import annotations

import argparse
from pathlib import Path

from quadsim.analysis.report import render
from quadsim.analysis.results import write_json
from quadsim.cli.outputs import require_writable
from quadsim.cli.progress import terminal_progress
from quadsim.studies.paper.published import published_columns
from quadsim.studies.paper.report import render_report
from quadsim.studies.paper.study import PLANTS, PaperStudy, run_paper_study, tune_pd_gains


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``paper`` sub-command."""
    p = sub.add_parser("paper", help="re-run the paper's study and write a report")
    p.add_argument(
        "--out",
        type=Path,
        default=Path("report"),
        metavar="DIR",
        help="output folder (default: ./report)",
    )
    p.add_argument("--plant", choices=("mujoco", "analytic", "both"), default="both")
    p.add_argument(
        "--tune",
        action="store_true",
        help="re-run tune-pd for both trajectories first and fly those gains",
    )
    p.add_argument("--no-mismatch", action="store_true", help="skip the wind-and-mismatch scenario")
    p.add_argument(
        "--no-observer", action="store_true", help='skip the "With the observer" (EKF) runs'
    )
    p.add_argument("--no-record", action="store_true", help="skip the rerun recordings")
    p.add_argument(
        "--no-fidelity", action="store_true", help="skip the plant-fidelity ladder (36 runs)"
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override applied to every scenario (e.g. duration_s=10 for a quick look)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Fly, then write report.md, results.json, figures and recordings into ``--out``."""
    plants = PLANTS if args.plant == "both" else (args.plant,)
    out: Path = args.out
    require_writable(out, option="--out")
    tuned: dict[str, Path] = {}
    summaries: dict[str, str] = {}
    if args.tune:
        tuned, summaries = tune_pd_gains(out)
    study = run_paper_study(
        plants=plants,
        tuned_gain_files=tuned,
        include_mismatch=not args.no_mismatch,
        include_observer=not args.no_observer,
        include_fidelity=not args.no_fidelity,
        overrides=args.set,
        progress_factory=lambda label: terminal_progress(label, enabled=not args.quiet),
    )
    study.tuning_summaries = summaries
    figures = _figures(study, out)
    (out / "report.md").write_text(render_report(study, figures))
    write_json(_results(study), out / "results.json")
    if not args.no_record:
        _recordings(study, out)
    print(f"wrote {out / 'report.md'} ({study.wall_s:.0f} s of flight computation)")
    diverged = [
        f"{r.study}/{r.plant}/{n}"
        for r in study.runs
        if not r.study.startswith("wind_mismatch")  # both mismatch scenarios: findings, not CI
        for n, e in r.doc["controllers"].items()
        if e["status"] != "ok"
    ]
    for name in diverged:
        print(f"DIVERGED: {name}")
    return 1 if diverged else 0


def _figures(study: PaperStudy, out: Path) -> dict[str, Path]:
    from quadsim.studies.paper.figures import (
        tracking_figure,  # matplotlib: imported only when drawing
    )

    figures = {}
    for run in study.runs:
        key = f"{run.study}_{run.plant}"
        title = f"{run.scenario.name} on the {run.plant} plant"
        figures[key] = tracking_figure(
            [r.log for r in run.results], out / f"{key}.png", title=title
        )
    if study.fidelity:
        from quadsim.studies.paper.fidelity import fidelity_figure

        figures["fidelity"] = fidelity_figure(study.fidelity, out / "fidelity.png")
    return figures


def _results(study: PaperStudy) -> dict:
    from quadsim.studies.paper.fidelity import fidelity_json

    return {
        "wall_s": study.wall_s,
        "runs": [{"study": r.study, "plant": r.plant, **r.doc} for r in study.runs],
        "fidelity": fidelity_json(study.fidelity),
    }


def _recordings(study: PaperStudy, out: Path) -> None:
    from quadsim.recording.session import record_results

    for run in study.runs:
        if run.plant == "mujoco":
            report = render(run.doc, *published_columns(run.doc, run.scenario.paper))
            line = record_results(out / f"{run.study}.rrd", run.scenario, run.results, report)
            print(line)
