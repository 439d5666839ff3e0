"""Steps per second of the Gymnasium environment ``quadsim/Tracking-v0`` (docs/gym.md, "Speed").

    python examples/gym_speed.py --plant mujoco --action rotor_speeds
    python examples/gym_speed.py --plant analytic --action wrench --episodes 3 --duration 5

Each episode holds the hover action (so it runs to the end), timed with ``time.perf_counter``;
prints the median and range of steps per second and the median reset time.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import gymnasium
import numpy as np

import quadsim.gym


def main(argv: list[str] | None = None) -> int:
    """Time the episodes and print one line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="helical")
    parser.add_argument("--action", default="rotor_speeds", choices=("rotor_speeds", "wrench"))
    parser.add_argument("--plant", default="mujoco", choices=("mujoco", "analytic"))
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--duration", type=float, default=20.0, help="episode length, s")
    args = parser.parse_args(argv)
    overrides = [f"plant.kind={args.plant}", f"duration_s={args.duration}"]
    env = gymnasium.make(
        quadsim.gym.ENV_ID, scenario=args.scenario, action=args.action, overrides=overrides
    )
    rates, resets, steps = [], [], 0
    hover = np.zeros(4, dtype=np.float32)
    try:
        for episode in range(args.episodes):
            started = time.perf_counter()
            env.reset(seed=episode)
            resets.append(time.perf_counter() - started)
            steps, done, started = 0, False, time.perf_counter()
            while not done:
                _, _, terminated, truncated, _ = env.step(hover)
                steps, done = steps + 1, terminated or truncated
            rates.append(steps / (time.perf_counter() - started))
    finally:
        env.close()
    print(
        f"{args.scenario} {args.action} {args.plant}: steps/s median {statistics.median(rates):.0f}"
        f" (min {min(rates):.0f}, max {max(rates):.0f}) over {args.episodes} episodes of {steps}"
        f" steps; reset median {1e3 * statistics.median(resets):.1f} ms"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
