"""Learn a planner: one shared policy for every drone, trained with CMA-ES on the native vector
environment, then compared with the paper's planners on p_success.

    python examples/learn_planner.py [--td 300 2400] [--generations 30] [--popsize 12]
        [--missions 32] [--eval-runs 2000] [--out results/learn]

Why CMA-ES (the ``cma`` package): the policy is small (24 numbers), the reward is sparse (the
base station notified or not, once per episode) and every candidate can be scored on many
whole missions at once by the vector environment; an evolution strategy needs neither
gradients nor value estimates, is robust to that sparsity, installs in seconds (pure Python
on numpy) and runs on two CPU cores. A PPO would need a deep-learning framework and many more
samples for the same sparse signal.

The policy: each drone steers toward the sum of a few vectors it observes, each weighted by a
linear function of scalars it observes. With ``s = (1, knows, route, hops, time_left)``:

    v = (s . a) u_heading + (s . b) u_bs + sum_k mask_k [(s_k . c) r_k + (s_k . d) u_k]

``u_heading`` its own heading, ``u_bs`` the unit vector to the base station, ``r_k`` and ``u_k``
the relative position and heading of neighbour k, ``s_k = (s, route_k, hops_k)``; the heading
is ``atan2(v_y, v_x)``. Rotation-equivariant, shared by all drones, 5 + 5 + 7 + 7 = 24
parameters. It can express "go on", "go home once you know", "spread from neighbours" and
"stay near those with a route", among others: the paper's schemes are built from the same
ingredients (docs/planners.md).

Each generation scores every candidate on the same ``--missions`` missions (common random
numbers), all candidates in one vector env; the fitness is the mean episode return under the
default rewards, with the mission time set to t_d, so that the return is about
``1[notified by t_d] + 0.1 1[detected]``. The learned policy is then evaluated on
``--eval-runs`` fresh missions, and the planners by ``simulate`` on as many runs.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import swarmscout
import swarmscout.env as senv
from swarmscout.metrics import wilson_interval

N_PARAMS = 24
PLANNERS = ("coverage", "connectivity", "detect_then_deliver")


def headings(theta: np.ndarray, obs: np.ndarray) -> np.ndarray:
    """The policy's heading (rad) for every drone: ``theta`` (E, 24) per environment, ``obs``
    (E, N, D) the vector env's observations. Vectorised over environments and drones."""
    e, n, d = obs.shape
    k = (d - 11) // 7
    a, b, c, dd = theta[:, 0:5], theta[:, 5:10], theta[:, 10:17], theta[:, 17:24]
    s = np.concatenate([np.ones((e, n, 1), obs.dtype), obs[..., [6, 7, 8, 9]]], axis=-1)  # (E, N, 5)
    ga = np.einsum("enf,ef->en", s, a)
    gb = np.einsum("enf,ef->en", s, b)
    bs = obs[..., 4:6]
    norm = np.linalg.norm(bs, axis=-1, keepdims=True)
    ubs = np.divide(bs, norm, out=np.zeros_like(bs), where=norm > 0)
    v = ga[..., None] * obs[..., 2:4] + gb[..., None] * ubs
    if k:
        nb = obs[..., 11:].reshape(e, n, k, 7)
        sk = np.concatenate([np.broadcast_to(s[:, :, None, :], (e, n, k, 5)), nb[..., 5:7]], axis=-1)
        gc = np.einsum("enkf,ef->enk", sk, c) * nb[..., 0]
        gd = np.einsum("enkf,ef->enk", sk, dd) * nb[..., 0]
        v = v + (gc[..., None] * nb[..., 1:3] + gd[..., None] * nb[..., 3:5]).sum(axis=2)
    return np.arctan2(v[..., 1], v[..., 0]).astype(np.float64)


def run_episodes(env: senv.SearchVectorEnv, theta: np.ndarray, seeds: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One episode per environment of ``env`` (environment i: run 0 of ``seeds[i]``) under the
    policy ``theta[i]``. Returns each episode's return, t_detect and t_notify (s, NaN if none)."""
    obs, _ = env.reset(seed=seeds)
    ne = env.num_envs
    ret = np.zeros(ne)
    t_detect = np.full(ne, np.nan)
    t_notify = np.full(ne, np.nan)
    live = np.ones(ne, bool)
    while live.any():
        obs, r, te, tr, info = env.step(headings(theta, obs))
        ret += np.where(live, r, 0.0)
        ended = live & (te | tr)
        if ended.any():
            t_detect[ended] = info["t_detect"][ended]
            t_notify[ended] = info["t_notify"][ended]
            live &= ~ended
    return ret, t_detect, t_notify


def initial_theta() -> np.ndarray:
    """Fly on: weight 1 on the own heading, nothing else."""
    x = np.zeros(N_PARAMS)
    x[0] = 1.0
    return x


def train(td: float, drones: int, generations: int, popsize: int, missions: int, seed: int,
          log=print) -> tuple[np.ndarray, list[dict]]:
    """CMA-ES over the policy's parameters for target duration ``td``; returns the best
    candidate's mean (the distribution's mean at the end) and the history."""
    import cma

    es = cma.CMAEvolutionStrategy(initial_theta(), 0.5, {"popsize": popsize, "seed": seed + 1, "verbose": -9})
    env = senv.vector_env(popsize * missions, drones=drones, mission_time=td)
    history = []
    for g in range(generations):
        t0 = time.perf_counter()
        cands = np.array(es.ask())
        seeds = [10_000 * (seed + 1) + g * missions + m for m in range(missions)] * popsize
        ret, _, tn = run_episodes(env, np.repeat(cands, missions, axis=0), seeds)
        fit = ret.reshape(popsize, missions).mean(axis=1)
        es.tell(list(cands), list(-fit))
        p = np.isfinite(tn).reshape(popsize, missions).mean(axis=1)
        history.append({"generation": g, "best_return": float(fit.max()), "mean_return": float(fit.mean()),
                        "best_p_success": float(p[fit.argmax()]), "seconds": time.perf_counter() - t0})
        log(f"t_d {td:g} s, generation {g}: best return {fit.max():.3f}, mean {fit.mean():.3f}, "
            f"p_success of the best {p[fit.argmax()]:.3f} ({time.perf_counter() - t0:.1f} s)")
    return np.asarray(es.result.xfavorite), history


def evaluate_policy(theta: np.ndarray, td: float, drones: int, runs: int, seed: int, batch: int = 500) -> dict:
    """p_success(td) of the policy over ``runs`` fresh missions, with its Wilson interval."""
    k = 0
    for start in range(0, runs, batch):
        m = min(batch, runs - start)
        env = senv.vector_env(m, drones=drones, mission_time=td)
        _, _, tn = run_episodes(env, np.tile(theta, (m, 1)), [seed + start + i for i in range(m)])
        k += int((tn <= td).sum())
    lo, hi = wilson_interval(k, runs)
    return {"p_success": k / runs, "lo": float(lo), "hi": float(hi), "runs": runs}


def cross_evaluate(theta: np.ndarray, tds: list[float], drones: int, runs: int, seed: int, batch: int = 500) -> dict:
    """p_success of the policy at every t_d of ``tds``, from missions of ``max(tds)`` seconds
    (so the policy's time-left feature runs over the longest mission)."""
    mission = max(tds)
    k = dict.fromkeys(tds, 0)
    for start in range(0, runs, batch):
        m = min(batch, runs - start)
        env = senv.vector_env(m, drones=drones, mission_time=mission)
        _, _, tn = run_episodes(env, np.tile(theta, (m, 1)), [seed + start + i for i in range(m)])
        for td in tds:
            k[td] += int((tn <= td).sum())
    out = {}
    for td in tds:
        lo, hi = wilson_interval(k[td], runs)
        out[td] = {"p_success": k[td] / runs, "lo": float(lo), "hi": float(hi), "runs": runs, "mission_time": mission}
    return out


def evaluate_planners(tds: list[float], drones: int, runs: int, seed: int, planners=PLANNERS) -> dict:
    out = {}
    for p in planners:
        recs = swarmscout.simulate(swarmscout.Scenario(planner=p, drones=drones), runs=runs, seed=seed)
        s = swarmscout.summarize(recs, tds)
        out[p] = {float(r.t_d): {"p_success": float(r.p_success), "lo": float(r.p_success_lo),
                                 "hi": float(r.p_success_hi), "runs": runs} for r in s.itertuples()}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--td", type=float, nargs="+", default=[300.0, 2400.0], help="target durations t_d (s)")
    ap.add_argument("--drones", type=int, default=26)
    ap.add_argument("--generations", type=int, nargs="+", default=[30],
                    help="CMA-ES generations, one value per t_d (the last one repeats)")
    ap.add_argument("--popsize", type=int, default=12)
    ap.add_argument("--missions", type=int, default=32, help="missions per candidate per generation")
    ap.add_argument("--eval-runs", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="results/learn")
    ap.add_argument("--cross", metavar="JSON", help="instead of training: evaluate the policies saved in "
                    "this file at every --td, in missions as long as the longest t_d")
    a = ap.parse_args(argv)
    if a.cross:
        saved = json.loads(Path(a.cross).read_text())
        print("| policy | " + " | ".join(f"p_success at t_d = {td:g} s" for td in a.td) + " |")
        print("| --- | " + " | ".join("---" for _ in a.td) + " |")
        for name, pol in saved["policies"].items():
            ev = cross_evaluate(np.asarray(pol["theta"]), a.td, saved["drones"], a.eval_runs, seed=3_000_000 + a.seed)
            print(f"| learned for t_d = {float(name):g} s, missions of {max(a.td):g} s | "
                  + " | ".join(_cell(ev[td]) for td in a.td) + " |")
        return 0
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    result: dict = {"drones": a.drones, "eval_runs": a.eval_runs, "policies": {}}
    for i, td in enumerate(a.td):
        t0 = time.perf_counter()
        gens = a.generations[min(i, len(a.generations) - 1)]
        theta, hist = train(td, a.drones, gens, a.popsize, a.missions, a.seed)
        train_s = time.perf_counter() - t0
        ev = evaluate_policy(theta, td, a.drones, a.eval_runs, seed=1_000_000 + a.seed)
        result["policies"][str(td)] = {"theta": theta.tolist(), "history": hist, "train_seconds": train_s,
                                       "evaluation": ev}
        (out / "learn_planner.json").write_text(json.dumps(result, indent=1))
        print(f"t_d = {td:g} s: learned policy p_success {ev['p_success']:.3f} "
              f"[{ev['lo']:.3f}, {ev['hi']:.3f}] ({train_s:.0f} s of training)")
    result["planners"] = evaluate_planners(a.td, a.drones, a.eval_runs, seed=2_000_000 + a.seed)
    print("\n| planner | " + " | ".join(f"p_success at t_d = {td:g} s" for td in a.td) + " |")
    print("| --- | " + " | ".join("---" for _ in a.td) + " |")
    for p, by_td in result["planners"].items():
        print(f"| {p} | " + " | ".join(_cell(by_td[float(td)]) for td in a.td) + " |")
    print("| learned (CMA-ES, one policy per t_d) | "
          + " | ".join(_cell(result["policies"][str(td)]["evaluation"]) for td in a.td) + " |")
    (out / "learn_planner.json").write_text(json.dumps(result, indent=1))
    print(f"\nwritten: {out / 'learn_planner.json'}", file=sys.stderr)
    return 0


def _cell(e: dict) -> str:
    return f"{e['p_success']:.3f} [{e['lo']:.3f}, {e['hi']:.3f}]" if math.isfinite(e["p_success"]) else "n/a"


if __name__ == "__main__":
    raise SystemExit(main())
