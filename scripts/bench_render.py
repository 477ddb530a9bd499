"""Frames per second of ``render_mode="rgb_array"`` (the PettingZoo environment, the team one
draws the same frames): ``python scripts/bench_render.py [--drones 26] [--steps 100]``. The
wall-clock rate and the CPU time per frame (what an idle core gives, on a shared machine)."""

from __future__ import annotations

import argparse
import time

import swarmscout.env as senv


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--drones", type=int, default=26)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    env = senv.parallel_env(drones=args.drones, render_mode="rgb_array")
    env.reset(seed=args.seed)
    env.render()  # the figure of the episode, drawn once
    spent, cpu, frames = 0.0, 0.0, 0
    for _ in range(args.steps):
        if not env.agents:
            env.reset()
        env.step(env.planner_actions())
        t0, c0 = time.perf_counter(), time.process_time()
        image = env.render()
        spent += time.perf_counter() - t0
        cpu += time.process_time() - c0
        frames += 1
    env.close()
    print(f"{args.drones} drones, {frames} frames of {image.shape[1]}x{image.shape[0]}: "
          f"{frames / spent:.1f} frames/s ({1000 * spent / frames:.1f} ms per frame; "
          f"{1000 * cpu / frames:.1f} ms of CPU time, {frames / cpu:.1f} frames/s on an idle core)")


if __name__ == "__main__":
    main()
