"""``quadsim tune-pd TRAJECTORY``: optimise the PD gains on a trajectory (paper Algorithm 1).

Prints the objective before and after, iterations, wall time and the rotor-speed constraint,
and writes the gains as a gain file with its provenance (no date, so a rerun writes the same
file). The optimisation itself is ``controllers.pd.tuning.tune_gains``.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any

from controllers.pd.law import PDOptions, save_gains
from controllers.pd.rollout import ClipHandling, TuningConfig
from quadsim.errors import ScenarioError
from quadsim.scenario.gains import TABLE1_GAINS, read_gain_file, shipped_gains
from quadsim.scenario.trajectories import TRAJECTORIES

if TYPE_CHECKING:
    from controllers.pd.tuning import TuningResult


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``tune-pd`` parser."""
    p = subparsers.add_parser(
        "tune-pd", help="optimise the PD gains on a trajectory", description=__doc__.splitlines()[0]
    )
    p.add_argument("trajectory", metavar="TRAJECTORY", help="trajectory name, paper defaults")
    p.add_argument("--out", type=Path, default=None, help="gain file to write")
    p.add_argument("--max-iter", type=int, default=100, help="optimiser iterations (100)")
    p.add_argument("--start", type=Path, default=None, help="start gains (default: Table I)")
    p.add_argument("--duration", type=float, default=80.0, help="horizon in s (80)")
    p.add_argument(
        "--clip-handling",
        choices=[c.value for c in ClipHandling],
        default=ClipHandling.CONSTRAINT.value,
        help="rotor limit as a smooth constraint (SLSQP) or the clipped loop (L-BFGS-B)",
    )
    p.add_argument("--max-tilt-rad", type=float, default=None, help="tilt limit on the refs")
    p.add_argument("--quiet", action="store_true", help="no per-iteration lines")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Tune, print the summary, write the gain file; return the exit code."""
    name = args.trajectory
    if name not in TRAJECTORIES:
        raise ScenarioError(f"unknown trajectory '{name}'; expected one of: "
                            + ", ".join(sorted(TRAJECTORIES)))  # fmt: skip
    if not args.duration > 0.0:
        raise ScenarioError(f"--duration must be > 0, got {args.duration}")
    if args.max_iter < 1:
        raise ScenarioError(f"--max-iter must be >= 1, got {args.max_iter}")
    start_path = _start_path(name, args.start)
    start = read_gain_file(start_path, context="--start")
    try:
        options = PDOptions(max_tilt_rad=args.max_tilt_rad)
    except ValueError as exc:
        raise ScenarioError(str(exc)) from exc
    config = TuningConfig(
        duration_s=args.duration, max_iter=args.max_iter,
        clip_handling=ClipHandling(args.clip_handling), options=options,
    )  # fmt: skip
    trajectory = TRAJECTORIES[name]()

    def progress(i: int, j: float) -> None:
        if not args.quiet:
            print(f"  iter {i:3d}  J = {j:.6g}", flush=True)

    print(f"tune-pd {name}: {config.n_steps} steps of {config.dt_s} s, start {start_path.name}")
    # scipy: imported only when tuning runs
    from controllers.pd.tuning import summary_text, tune_gains

    result = tune_gains(trajectory, start, config=config, progress=progress)
    print(summary_text(result, config.clip_handling))
    out = args.out or Path(f"pd_tuned_{name}.yaml")
    meta = _provenance(name, trajectory, start_path, config, result)
    header = (f"PD gains tuned by `quadsim tune-pd {name}` (paper Algorithm 1, eq. 12-13).\n"
              "Provenance under meta; see docs/pd.md.")  # fmt: skip
    try:
        save_gains(result.gains, out, meta=meta, header=header)
    except OSError as exc:
        raise ScenarioError(f"{out}: cannot write gain file: {exc.strerror}") from exc
    print(f"wrote {out}")
    return 0


def _start_path(name: str, start: Path | None) -> Path:
    if start is not None:
        return start
    if name not in TABLE1_GAINS:
        raise ScenarioError(f"no Table I gains for trajectory '{name}'; pass --start FILE")
    return shipped_gains()[TABLE1_GAINS[name]]


def _provenance(
    name: str, trajectory: Any, start: Path, config: TuningConfig, r: TuningResult
) -> dict[str, Any]:
    def plain(v: Any) -> Any:
        return list(v) if isinstance(v, tuple) else v

    return {
        "trajectory": name,
        "trajectory_params": {k: plain(v) for k, v in dataclasses.asdict(trajectory).items()},
        "start_gains": start.name,
        "duration_s": config.duration_s,
        "dt_s": config.dt_s,
        "weight": config.weight,
        "gain_bounds": [config.gain_min, config.gain_max],
        "clip_handling": config.clip_handling.value,
        "max_tilt_rad": config.options.max_tilt_rad,
        "objective_start": r.start_flown.objective,
        "objective_tuned": r.final_flown.objective,
        "max_rotor_speed_tuned_rad_s": r.final.max_rotor_speed_rad_s,
        "iterations": r.iterations,
        "optimiser_message": r.message,
    }
