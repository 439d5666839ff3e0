"""Fly the SE(3) example beside the paper's NMPC and PD on both paper trajectories, from Python.

    python examples/compare_se3.py                 # 80 s each, MuJoCo plant, about 1 min
    python examples/compare_se3.py --duration 5    # a quick look

Prints a Table VI-style comparison (ISE, ITAE) and exits 1 if any run diverged.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import quadsim

HERE = Path(__file__).resolve().parent
SCENARIOS = ("helical_se3.yaml", "lissajous_se3.yaml")


def main(argv: list[str] | None = None) -> int:
    """Run both scenarios and print ISE and ITAE per controller."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, help="flight time, s (default: the file's)")
    parser.add_argument("--plant", choices=("mujoco", "analytic"), help="override the plant")
    args = parser.parse_args(argv)
    overrides = [] if args.duration is None else [f"duration_s={args.duration}"]
    print(f"{'trajectory':<14} {'controller':<10} {'ISE (m^2 s)':>12} {'ITAE (m s^2)':>13}  status")
    failed = False
    for name in SCENARIOS:
        scenario = quadsim.load_scenario(HERE / name, overrides)
        results = quadsim.run(scenario, plant=args.plant)
        for controller, run in results.items():
            m = run.metrics
            print(
                f"{scenario.name:<14} {controller:<10} "
                f"{m['ise']:>12.4g} {m['itae']:>13.4g}  {run.status}"
            )
            failed = failed or run.status != "ok"
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
