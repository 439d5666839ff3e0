"""``quadsim validate-model``: does an MJCF quadrotor fly like the analytic model?

Exit 0 when every open-loop sequence stays within the tolerances, 1 when one does not, 2 when
the model file is missing, malformed or not a quadrotor (raised as ``ModelError``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from quadsim.plants.model_check import ModelCheckReport, check_model, overridden_fields


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``validate-model`` parser."""
    parser = subparsers.add_parser(
        "validate-model",
        help="fly open-loop inputs on MuJoCo and on the analytic model and compare",
        description=__doc__.splitlines()[0],
    )
    parser.add_argument(
        "--model", type=Path, default=None, help="MJCF file (default: the shipped quadrotor)"
    )
    parser.add_argument("--json", type=Path, default=None, help="also write the results here")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the check, print the table, optionally write JSON; return the exit code."""
    report = check_model(args.model)
    print(format_report(report))
    if args.json is not None:
        try:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(report.to_json_dict(), indent=2) + "\n")
        except OSError as exc:
            print(
                f"quadsim: error: {args.json}: cannot write JSON: {exc.strerror}", file=sys.stderr
            )
            return 2
    return 0 if report.passed else 1


def format_report(report: ModelCheckReport) -> str:
    """Human-readable table of properties and per-sequence deviations."""
    f, fl, tol = report.file, report.flown, report.tolerances
    lines = [
        f"model: {report.model_path}",
        f"integrator: {fl.integrator}, timestep {fl.timestep_s * 1e3:g} ms",
        f"mass_kg:      file {f.mass_kg:.6g}  flown {fl.mass_kg:.6g}",
        f"inertia_kgm2: file {_triple(f.inertia_kgm2)}  flown {_triple(fl.inertia_kgm2)}",
        f"hover rotor speed: {report.hover_rotor_speed_rad_s:.4f} rad/s",
    ]
    changed = overridden_fields(f, fl)
    if changed:
        lines.append("overridden from QuadParams (file differs): " + ", ".join(changed))
    lines += [
        "",
        f"{'sequence':<12} {'max pos [m]':>12} {'max vel [m/s]':>14} {'max att [rad]':>14}  result",
    ]
    for s in report.sequences:
        verdict = "ok" if s.passed else "FAIL"
        lines.append(
            f"{s.name:<12} {s.max_position_error_m:12.3e} {s.max_velocity_error_m_s:14.3e} "
            f"{s.max_attitude_error_rad:14.3e}  {verdict}"
        )
    lines += [
        f"{'tolerance':<12} {tol.position_m:12.1e} {tol.velocity_m_s:14.1e} "
        f"{tol.attitude_rad:14.1e}",
        "",
        "PASS: MuJoCo plant matches the analytic model"
        if report.passed
        else "FAIL: MuJoCo plant deviates from the analytic model beyond tolerance",
    ]
    return "\n".join(lines)


def _triple(values: tuple[float, float, float]) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in values) + ")"
