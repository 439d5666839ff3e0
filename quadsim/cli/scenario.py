"""``quadsim scenario NAME_OR_PATH``: fly a scenario, print the paper-style tables."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from quadsim.analysis.report import render
from quadsim.analysis.results import results_document, write_csv, write_json
from quadsim.cli.outputs import require_writable
from quadsim.cli.progress import terminal_progress
from quadsim.errors import QuadsimError
from quadsim.scenario.loading import load_scenario
from quadsim.sim.runner import run_scenario
from quadsim.studies.paper.published import check_labels, published_columns


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``scenario`` sub-command."""
    p = sub.add_parser("scenario", help="fly a scenario and report the paper's metrics")
    p.add_argument("scenario", help="shipped scenario name (see 'quadsim list') or a YAML path")
    p.add_argument(
        "--controller",
        action="append",
        default=[],
        metavar="NAME",
        help="fly only this controller (repeatable; default: all in the scenario)",
    )
    p.add_argument("--plant", choices=("mujoco", "analytic"), help="override the scenario's plant")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override any scenario value, e.g. plant.mass_scale=1.2 (repeatable)",
    )
    p.add_argument("--json", type=Path, metavar="FILE", help="write results as JSON")
    p.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="write DIR/results.json and DIR/NAME.csv per controller",
    )
    p.add_argument("--record", type=Path, metavar="FILE.rrd", help="save a rerun recording")
    p.add_argument(
        "--spawn",
        action="store_true",
        help="also open the rerun viewer (only when a display is available)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load, fly, report; exit 1 if a run diverged or a threshold was missed."""
    overrides = list(args.set)
    if args.plant:
        overrides.append(f"plant.kind={args.plant}")
    scenario = load_scenario(args.scenario, overrides)
    _check_outputs(args)
    check_labels(
        scenario.source, scenario.paper, {c.name: c.paper_column for c in scenario.controllers}
    )
    results = run_scenario(
        scenario,
        controllers=args.controller,
        progress_factory=lambda name: terminal_progress(name, enabled=not args.quiet),
    )
    doc = results_document(scenario, results)
    failures = doc["thresholds"]["failures"]
    report = render(doc, *published_columns(doc, scenario.paper))
    print(report)
    if args.json:
        write_json(doc, args.json)
    if args.out:
        write_json(doc, args.out / "results.json")
        for result in results:
            write_csv(result, args.out / f"{result.spec.name}.csv")
    recorded = True
    if args.record or args.spawn:
        recorded = _record(args, scenario, results, report)
    for line in failures:
        print(f"THRESHOLD FAILED: {line}", file=sys.stderr)
    diverged = [r.spec.name for r in results if r.status != "ok"]
    for name in diverged:
        print(f"DIVERGED: {name}", file=sys.stderr)
    return 1 if failures or diverged or not recorded else 0


def _check_outputs(args: argparse.Namespace) -> None:
    """Every output location is writable before the first flight."""
    for option, folder in (
        ("--out", args.out),
        ("--json", args.json and args.json.parent),
        ("--record", args.record and args.record.parent),
    ):
        if folder is not None:
            require_writable(folder, option=option)


def _record(args: argparse.Namespace, scenario, results, report: str) -> bool:  # noqa: ANN001
    """Write the recording; a failure is reported in one line and the results stay written."""
    from quadsim.recording.session import record_results

    try:
        info = record_results(args.record, scenario, results, report, spawn=args.spawn)
    except (OSError, QuadsimError, RuntimeError) as exc:
        kept = ", ".join(str(p) for p in (args.json, args.out) if p) or "stdout (the tables)"
        reason = " ".join(str(exc).split())
        print(
            f"quadsim: error: recording {args.record or '(viewer)'} not written ({reason}); "
            f"the results are kept in {kept}",
            file=sys.stderr,
        )
        return False
    print(info)
    return True
