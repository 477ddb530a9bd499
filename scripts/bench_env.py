"""Agent-steps per second of the learning environments, side by side with other simulators'.

    python scripts/bench_env.py [--seconds 3] [--drones 6 26 100] [--envs 256]
        [--dsse-python /tmp/dsse-venv/bin/python] [--vmas-python /tmp/vmas-venv/bin/python]

Measures, in one run on this machine: swarmscout's PettingZoo env (``parallel_env``, one
mission, actions as a dict per step) and its native vector env (``vector_env``, ``--envs``
missions per call), both on the paper's scenario with N drones and uniformly random headings,
observations included; and, when their interpreters are given (each in its own virtual
environment, since they pin their own dependencies), the Drone Swarm Search environment
``DSSE`` (PettingZoo, grid 40, N drones, random moves) and VMAS on the CPU (its ``discovery``
scenario, N agents, ``--envs`` vectorised environments, random actions). An agent-step is one
drone's action and observation for one step. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

DSSE_CODE = r"""
import json, sys, time
import numpy as np
from DSSE import DroneSwarmSearch
n, seconds = int(sys.argv[1]), float(sys.argv[2])
env = DroneSwarmSearch(grid_size=40, drone_amount=n, timestep_limit=200, person_amount=1, render_mode="ansi")
env.reset(seed=0)
k = env.action_space(env.agents[0]).n
rng = np.random.default_rng(0)
for _ in range(20):  # DSSE compiles its functions with numba at their first calls: not timed
    env.step(dict(zip(env.agents, rng.integers(0, k, len(env.agents)).tolist())))
    if not env.agents:
        env.reset()
env.reset(seed=0)
steps, t0 = 0, time.perf_counter()
while time.perf_counter() - t0 < seconds:
    acts = dict(zip(env.agents, rng.integers(0, k, len(env.agents)).tolist()))
    obs, r, te, tr, info = env.step(acts)
    steps += len(acts)
    if not env.agents or any(te.values()) or any(tr.values()):
        env.reset()
print(json.dumps(steps / (time.perf_counter() - t0)))
"""

VMAS_CODE = r"""
import json, sys, time
import torch, vmas
n, seconds, envs = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
torch.set_num_threads(2)
env = vmas.make_env("discovery", num_envs=envs, device="cpu", continuous_actions=True, n_agents=n, seed=0)
env.reset()
steps, t0 = 0, time.perf_counter()
while time.perf_counter() - t0 < seconds:
    acts = [env.get_random_action(a) for a in env.agents]
    env.step(acts)
    steps += n * envs
print(json.dumps(steps / (time.perf_counter() - t0)))
"""


def bench_parallel(n: int, seconds: float) -> float:
    import swarmscout.env as senv

    env = senv.parallel_env(drones=n)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    pool = rng.uniform(-np.pi, np.pi, (64, n, 1))
    steps, k, t0 = 0, 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        acts = dict(zip(env.agents, pool[k % 64]))
        env.step(acts)
        steps += len(acts)
        k += 1
        if not env.agents:
            env.reset()
    return steps / (time.perf_counter() - t0)


def bench_vector(n: int, seconds: float, envs: int, threads: int) -> float:
    import swarmscout.env as senv

    env = senv.vector_env(envs, drones=n, threads=threads)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    pool = rng.uniform(-np.pi, np.pi, (8, envs, n))
    steps, k, t0 = 0, 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        env.step(pool[k % 8])
        steps += envs * n
        k += 1
    return steps / (time.perf_counter() - t0)


def _loops(n: int) -> dict[str, tuple]:
    """The three step loops on the same missions with the same random headings (64 of them,
    the k-th step takes ``k % 64``): ``name: (step(k), ended(), reset())``; the PettingZoo env,
    the engine's own step call with ready headings (nothing of the env's Python code) and the
    team env, each reset at seed 0."""
    import swarmscout.env as senv

    rng = np.random.default_rng(0)
    pool = rng.uniform(-np.pi, np.pi, (64, n))
    pz, team = senv.parallel_env(drones=n), senv.SearchEnv(drones=n)
    acts = [dict(zip(pz.possible_agents, p[:, None])) for p in pool]
    raw = [np.ascontiguousarray(p[None]) for p in pool]
    m = team._m
    pz.reset(seed=0)
    team.reset(seed=0)
    return {
        "pettingzoo": (lambda k: pz.step(acts[k % 64]), lambda: not pz.agents, pz.reset),
        "engine": (lambda k: m.v.step(raw[k % 64], m._out), lambda: m.terminated[0] or m.truncated[0], team.reset),
        "team": (lambda k: team.step(pool[k % 64]), lambda: not team._running, team.reset),
    }


def step_times(n: int, steps: int, chunk: int = 200) -> dict[str, float]:
    """Microseconds per step of the PettingZoo env and the team env with random headings, and
    of the engine's step underneath (the same missions, stepped by the engine's own call with
    ready headings), in alternating chunks of ``chunk`` steps; the medians over the chunks, and
    the median difference between an env's chunk and the engine's next to it: the env's
    per-step overhead."""
    runs = _loops(n)

    def timed(step, ended, reset) -> float:
        t0 = time.perf_counter()
        for k in range(chunk):
            step(k)
            if ended():
                reset()
        return (time.perf_counter() - t0) / chunk * 1e6

    t: dict[str, list[float]] = {"pettingzoo": [], "team": [], "engine": []}
    for _ in range(max(1, steps // chunk)):
        for name, run in runs.items():
            t[name].append(timed(*run))
    e = np.array(t["engine"])
    out = {k: float(np.median(v)) for k, v in t.items()}
    out["pettingzoo_overhead"] = float(np.median(np.array(t["pettingzoo"]) - e))
    out["team_overhead"] = float(np.median(np.array(t["team"]) - e))
    return out


def count_loop(which: str, n: int, steps: int) -> None:
    """``steps`` steps of one loop of [`_loops`] (``pettingzoo``, ``team`` or ``engine``) run
    inside ``functools.reduce``: under ``valgrind --tool=callgrind
    --toggle-collect=functools_reduce`` only the loop's instructions are counted, on the calling
    thread (the engine steps on a worker thread of its own, so an env's count minus the
    engine's is the env's Python-side cost)."""
    import functools

    step, ended, reset = _loops(n)[which]

    def one(_: None, k: int) -> None:
        step(k)
        if ended():
            reset()

    functools.reduce(one, range(steps), None)


def run_other(python: str, code: str, *args: object) -> float | None:
    out = subprocess.run([python, "-c", code, *map(str, args)], capture_output=True, text=True,
                         env={**os.environ, "SDL_VIDEODRIVER": "dummy", "PYGAME_HIDE_SUPPORT_PROMPT": "1"})
    if out.returncode != 0:
        print(f"{python}: failed\n{out.stderr[-2000:]}", file=sys.stderr)
        return None
    return float(json.loads(out.stdout.strip().splitlines()[-1]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--drones", type=int, nargs="+", default=[6, 26, 100])
    ap.add_argument("--envs", type=int, default=256, help="missions of the vector env (and VMAS environments)")
    ap.add_argument("--threads", type=int, default=0, help="threads of the vector env (0: every core)")
    ap.add_argument("--dsse-python", help="the interpreter of a virtual environment with DSSE installed")
    ap.add_argument("--vmas-python", help="the interpreter of a virtual environment with vmas installed")
    ap.add_argument("--json", help="also write the figures to this file")
    ap.add_argument("--overhead", type=int, metavar="STEPS",
                    help="instead: microseconds per step of the PettingZoo and team envs and of the engine's step "
                         "under them (STEPS steps each, one line of JSON per team size)")
    ap.add_argument("--count", choices=["pettingzoo", "team", "engine"],
                    help="instead: run --steps steps of this loop for callgrind's instruction count (at the first "
                         "--drones size): PYTHONHASHSEED=0 valgrind --tool=callgrind --toggle-collect=functools_reduce "
                         "python scripts/bench_env.py --count pettingzoo --drones 26 --steps 100")
    ap.add_argument("--steps", type=int, default=100, help="steps of --count")
    a = ap.parse_args(argv)
    if a.count:
        count_loop(a.count, a.drones[0], a.steps)
        return 0
    if a.overhead:
        for n in a.drones:
            print(json.dumps({"drones": n, **{k: round(v, 2) for k, v in step_times(n, a.overhead).items()}}))
        return 0
    rows = []
    for n in a.drones:
        row = {"drones": n}
        if a.dsse_python:
            row["dsse"] = run_other(a.dsse_python, DSSE_CODE, n, a.seconds)
        if a.vmas_python:
            row["vmas"] = run_other(a.vmas_python, VMAS_CODE, n, a.seconds, a.envs)
        row["parallel"] = bench_parallel(n, a.seconds)
        row["vector"] = bench_vector(n, a.seconds, a.envs, a.threads)
        rows.append(row)
        print(json.dumps(row), file=sys.stderr)
    cols = [c for c in ("parallel", "vector", "dsse", "vmas") if any(c in r for r in rows)]
    print("| drones | " + " | ".join(f"{c} agent-steps/s" for c in cols) + (" | vector / dsse |" if "dsse" in cols else " |"))
    print("| ---: | " + " | ".join("---:" for _ in cols) + (" | ---: |" if "dsse" in cols else " |"))
    for r in rows:
        cells = [f"{r[c]:,.0f}" if r.get(c) else "n/a" for c in cols]
        ratio = [f"{r['vector'] / r['dsse']:.0f}x" if r.get("dsse") else "n/a"] if "dsse" in cols else []
        print(f"| {r['drones']} | " + " | ".join(cells + ratio) + " |")
    load = os.getloadavg()
    print(f"\n{os.cpu_count()} cores, load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} (1 / 5 / 15 min)")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
