"""Learn a planner: one shared policy for every drone, trained with CMA-ES on the native vector
environment, then compared with the paper's planners on p_success.

    python examples/learn_planner.py [--td 300 2400] [--generations 30] [--popsize 12]
        [--missions 32] [--eval-runs 2000] [--out results/learn] [--policy basic|extended|late]
        [--reference PLANNER] [--fitness return|p_success] [--sigma 0.5] [--init JSON] [--threads 0]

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

``--policy extended`` (40 parameters) adds the tangent around the base station (the unit vector
to it turned by 90 degrees) as a third own vector, and lets the weights see the distance to the
base station (with its square and its product with the time left) and, for a neighbour, its
distance; ``--policy late`` (43) also a hinge, how far the drone is beyond the distance from
which it could still come back within r_c of the base station by t_d. With ``--reference
PLANNER`` either also weighs the heading that built-in planner would fly now (one more observed
vector, 48 or 52 parameters) and starts by following it. ``--fitness p_success`` scores a
candidate by the fraction of its missions notified; ``--init`` starts CMA-ES from a saved policy.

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


# The extended policy (``--policy extended``): the basic one's vectors plus the tangent (the unit
# vector to the base station turned by +90 degrees, for spirals around it), and weights that see the
# distance to the base station (so that a drone can fly out early and come back in time) and, for a
# neighbour, its distance. ``dist`` is the distance to the base station in half area sides.
# ``--policy late`` adds one more scalar, how late the drone is: by how far (in r_c) it is beyond
# the distance from which it could still fly back within r_c of the base station by t_d,
# max(0, (rho - r_c - v (T - t)) / r_c), a hinge the linear weights cannot make of dist and time left.
EXT_OWN = ("1", "knows", "route", "hops", "time left", "dist", "dist x time left", "dist^2")
EXT_NB = ("1", "knows", "route", "time left", "dist", "route_k", "hops_k", "|r_k|")
EXT_OWN_VECTORS = ("heading", "to the base station", "tangent")
EXT_NB_VECTORS = ("position", "heading")
N_EXT = len(EXT_OWN) * len(EXT_OWN_VECTORS) + len(EXT_NB) * len(EXT_NB_VECTORS)  # 40
N_EXT_REF = N_EXT + len(EXT_OWN)  # 48: also a weight on the reference planner's heading
N_LATE = N_EXT + len(EXT_OWN_VECTORS)  # 43: with "late"
N_LATE_REF = N_LATE + len(EXT_OWN) + 1  # 52


_EXTENDED_LAYOUTS = {N_EXT: (False, False), N_EXT_REF: (True, False), N_LATE: (False, True), N_LATE_REF: (True, True)}


def extended_layout(n_params: int) -> tuple[bool, bool]:
    """(observes the reference heading, has the "late" scalar) for an extended policy's size."""
    return _EXTENDED_LAYOUTS[n_params]


def is_extended(n_params: int) -> bool:
    """Whether a policy of ``n_params`` weights is an extended (or late) one, not the basic 24."""
    return n_params in _EXTENDED_LAYOUTS


def policy_size(policy: str, reference: bool) -> int:
    """The number of weights of ``--policy`` (with ``--reference`` or not)."""
    return {"basic": N_PARAMS, "extended": N_EXT_REF if reference else N_EXT,
            "late": N_LATE_REF if reference else N_LATE}[policy]


def return_geometry(drones: int, td: float) -> tuple[float, float]:
    """(L / r_c, v t_d / r_c) of the scenario, for the "late" scalar."""
    sc = swarmscout.Scenario(drones=drones, mission_time=td)
    return sc.area_side / sc.comm_range, sc.speed * td / sc.comm_range


def extended_direction(theta, obs, reference: bool = False, xp=np, geometry: tuple[float, float] | None = None):
    """The extended policy's direction (not normalised) for observations ``obs`` (..., D), D = 11 +
    7 K, or 13 + 7 K with the reference planner's heading (cos, sin) last; ``theta`` (..., P)
    broadcasts against ``obs``'s leading dimensions. ``xp`` is numpy or jax.numpy; ``geometry``
    (see ``return_geometry``) is needed by a policy with the "late" scalar."""
    k = (obs.shape[-1] - 11 - (2 if reference else 0)) // 7
    late = extended_layout(theta.shape[-1])[1]
    no, nv = len(EXT_OWN) + late, len(EXT_NB)
    bs = obs[..., 4:6]
    dist = xp.sqrt((bs * bs).sum(-1, keepdims=True))
    ubs = xp.where(dist > 0, bs / xp.maximum(dist, 1e-9), 0.0)
    tang = xp.concatenate([-ubs[..., 1:], ubs[..., :1]], -1)
    d = 2.0 * dist
    tl = obs[..., 9:10]
    s = [xp.ones_like(d), obs[..., 6:10], d, d * tl, d * d]
    if late:
        side, reach = geometry
        s.append(xp.maximum(dist * side - 1.0 - reach * tl, 0.0))
    s = xp.concatenate(s, -1)
    w = [(s * theta[..., i * no:(i + 1) * no]).sum(-1, keepdims=True) for i in range(3)]
    v = w[0] * obs[..., 2:4] + w[1] * ubs + w[2] * tang
    if reference:
        ref = obs[..., 11 + 7 * k:13 + 7 * k]
        v = v + (s * theta[..., 3 * no + 2 * nv:4 * no + 2 * nv]).sum(-1, keepdims=True) * ref
    if k:
        nb = obs[..., 11:11 + 7 * k].reshape(obs.shape[:-1] + (k, 7))
        r, u = nb[..., 1:3], nb[..., 3:5]
        rn = xp.sqrt((r * r).sum(-1, keepdims=True))
        own = xp.concatenate([s[..., :3], s[..., 4:6]], -1)
        sk = xp.concatenate([xp.broadcast_to(own[..., None, :], r.shape[:-1] + (5,)), nb[..., 5:7], rn], -1)
        base = 3 * no
        c = (sk * theta[..., None, base:base + nv]).sum(-1, keepdims=True)
        e = (sk * theta[..., None, base + nv:base + 2 * nv]).sum(-1, keepdims=True)
        v = v + (nb[..., 0:1] * (c * r + e * u)).sum(-2)
    return v


def policy_headings(theta: np.ndarray, obs: np.ndarray, reference: bool = False,
                    geometry: tuple[float, float] | None = None) -> np.ndarray:
    """Headings (rad) of the basic (24 parameters) or the extended policy, ``theta`` (E, P) per
    environment, ``obs`` (E, N, D)."""
    if theta.shape[-1] == N_PARAMS:
        return headings(theta, obs)
    v = extended_direction(theta[:, None, :], obs, reference, geometry=geometry)
    return np.arctan2(v[..., 1], v[..., 0]).astype(np.float64)


def with_reference(obs: np.ndarray, info: dict) -> np.ndarray:
    """The observations with the reference planner's heading (cos, sin) appended per drone."""
    p = info["planner_headings"][..., None]
    return np.concatenate([obs, np.cos(p), np.sin(p)], axis=-1, dtype=np.float32)


def initial_extended(reference: bool = False, late: bool = False) -> np.ndarray:
    """The extended policy's start: with a reference, follow it; else a hand-made spiral: fly on,
    outward, turning along the tangent more the farther out, away from the neighbours, and
    home once you know."""
    no, nv = len(EXT_OWN) + late, len(EXT_NB)
    x = np.zeros(3 * no + 2 * nv + (no if reference else 0))
    if reference:
        x[3 * no + 2 * nv] = 1.0
    else:
        x[0] = 1.0  # fly on
        x[no] = -1.0  # away from the base station
        x[no + 1] = 4.0  # ... but toward it once you know (-1 + 4)
        x[2 * no + 5] = 2.1  # tangent x dist: an arm every 6 km of circumference for 6 drones
        x[3 * no] = -3.0  # away from the neighbours
    return x


def add_late(theta: np.ndarray) -> np.ndarray:
    """An extended policy's weights as a "late" policy's: the same policy, a zero weight on "late"."""
    reference, late = extended_layout(len(theta))
    if late:
        return np.asarray(theta, float)
    no, nv = len(EXT_OWN), len(EXT_NB)
    own = [theta[i * no:(i + 1) * no] for i in range(3)] + ([theta[3 * no + 2 * nv:]] if reference else [])
    own = [np.append(w, 0.0) for w in own]
    return np.concatenate(own[:3] + [theta[3 * no:3 * no + 2 * nv]] + own[3:])


def run_episodes(env: senv.SearchVectorEnv, theta: np.ndarray, seeds: list[int], reference: bool = False,
                 geometry: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One episode per environment of ``env`` (environment i: run 0 of ``seeds[i]``) under the
    policy ``theta[i]``. Returns each episode's return, t_detect and t_notify (s, NaN if none)."""
    obs, info = env.reset(seed=seeds)
    ne = env.num_envs
    ret = np.zeros(ne)
    t_detect = np.full(ne, np.nan)
    t_notify = np.full(ne, np.nan)
    live = np.ones(ne, bool)
    while live.any():
        o = with_reference(obs, info) if reference else obs
        obs, r, te, tr, info = env.step(policy_headings(theta, o, reference, geometry))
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


def mission_env(num_envs: int, drones: int, td: float, reference: str | None = None,
                threads: int = 0) -> senv.SearchVectorEnv:
    """``num_envs`` missions of ``td`` seconds; ``reference`` the scenario's planner, whose
    headings the extended policy may observe (None: the default planner, not observed)."""
    fields = {"planner": reference} if reference else {}
    return senv.vector_env(num_envs, drones=drones, mission_time=td, threads=threads, **fields)


def train(td: float, drones: int, generations: int, popsize: int, missions: int, seed: int,
          log=None, policy: str = "basic", reference: str | None = None, fitness: str = "return",
          sigma: float = 0.5, threads: int = 0, checkpoint: Path | None = None,
          x0: np.ndarray | None = None) -> tuple[np.ndarray, list[dict]]:
    """CMA-ES over the policy's parameters for target duration ``td``; returns the best
    candidate's mean (the distribution's mean at the end) and the history; with ``checkpoint``,
    that mean after every generation is written there too. ``x0``: the start (default: see
    ``initial_theta`` and ``initial_extended``). ``fitness``: the mean
    return, or the fraction of missions notified (``"p_success"``, ties broken by the return)."""
    import cma

    log = log or (lambda msg: print(msg, flush=True))  # a long run's progress shows as it goes
    if x0 is None:
        x0 = initial_theta() if policy == "basic" else initial_extended(bool(reference), policy == "late")
    es = cma.CMAEvolutionStrategy(x0, sigma, {"popsize": popsize, "seed": seed + 1, "verbose": -9})
    env = mission_env(popsize * missions, drones, td, reference, threads)
    geometry = return_geometry(drones, td)
    history = []
    for g in range(generations):
        t0 = time.perf_counter()
        cands = np.array(es.ask())
        seeds = [10_000 * (seed + 1) + g * missions + m for m in range(missions)] * popsize
        ret, _, tn = run_episodes(env, np.repeat(cands, missions, axis=0), seeds, bool(reference), geometry)
        fit = ret.reshape(popsize, missions).mean(axis=1)
        p = np.isfinite(tn).reshape(popsize, missions).mean(axis=1)
        es.tell(list(cands), list(-(p + 1e-3 * fit) if fitness == "p_success" else -fit))
        history.append({"generation": g, "best_return": float(fit.max()), "mean_return": float(fit.mean()),
                        "best_p_success": float(p[fit.argmax()]), "mean_p_success": float(p.mean()),
                        "seconds": time.perf_counter() - t0})
        log(f"t_d {td:g} s, generation {g}: best return {fit.max():.3f}, mean {fit.mean():.3f}, "
            f"p_success of the best {p[fit.argmax()]:.3f}, mean {p.mean():.3f} ({time.perf_counter() - t0:.1f} s)")
        if checkpoint is not None:
            checkpoint.write_text(json.dumps({"td": td, "generation": g, "theta": list(es.result.xfavorite)}))
    return np.asarray(es.result.xfavorite), history


def evaluate_policy(theta: np.ndarray, td: float, drones: int, runs: int, seed: int, batch: int = 500,
                    reference: str | None = None, threads: int = 0) -> dict:
    """p_success(td) of the policy over ``runs`` fresh missions, with its Wilson interval."""
    k = 0
    for start in range(0, runs, batch):
        m = min(batch, runs - start)
        env = mission_env(m, drones, td, reference, threads)
        _, _, tn = run_episodes(env, np.tile(theta, (m, 1)), [seed + start + i for i in range(m)], bool(reference),
                                return_geometry(drones, td))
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


def evaluate_planners(tds: list[float], drones: int, runs: int, seed: int, planners=PLANNERS,
                      threads: int | None = None) -> dict:
    out = {}
    for p in planners:
        recs = swarmscout.simulate(swarmscout.Scenario(planner=p, drones=drones), runs=runs, seed=seed,
                                   threads=threads)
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
    ap.add_argument("--policy", choices=("basic", "extended", "late"), default="basic",
                    help="basic: the 24-parameter policy; extended: also the tangent around the base station and "
                         "weights that see the distance to it and to each neighbour (40 parameters); late: "
                         "extended, the weights also seeing how late the drone is to come back (43)")
    ap.add_argument("--reference", choices=PLANNERS, help="extended policy: also weigh the heading this "
                    "built-in planner would fly now (8 more parameters), starting by following it")
    ap.add_argument("--fitness", choices=("return", "p_success"), default="return",
                    help="CMA-ES fitness: the mean return, or the fraction notified (ties broken by the return)")
    ap.add_argument("--sigma", type=float, default=0.5, help="CMA-ES initial step size")
    ap.add_argument("--threads", type=int, default=0, help="engine threads (0: every core)")
    ap.add_argument("--init", metavar="JSON", help="start CMA-ES from the policy for each t_d in this "
                    "learn_planner.json (or the checkpoint.json of a run), e.g. with more missions and a smaller "
                    "--sigma; an extended policy's weights start a late one with a zero weight on late")
    ap.add_argument("--cross", metavar="JSON", help="instead of training: evaluate the policies saved in "
                    "this file at every --td, in missions as long as the longest t_d")
    a = ap.parse_args(argv)
    if a.reference and a.policy == "basic":
        ap.error("--reference: needs --policy extended or late")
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
    result: dict = {"drones": a.drones, "eval_runs": a.eval_runs, "policy": a.policy, "reference": a.reference,
                    "policies": {}}
    for i, td in enumerate(a.td):
        t0 = time.perf_counter()
        gens = a.generations[min(i, len(a.generations) - 1)]
        x0 = None
        if a.init:
            init = json.loads(Path(a.init).read_text())
            x0 = np.asarray(init["theta"] if "theta" in init else init["policies"][str(td)]["theta"])
            if a.policy == "late" and is_extended(len(x0)):
                x0 = add_late(x0)
            want = policy_size(a.policy, bool(a.reference))
            if len(x0) != want:
                ap.error(f"--init: {a.init} holds a policy of {len(x0)} weights; --policy {a.policy}"
                         f"{' with --reference' if a.reference else ''} has {want}")
        theta, hist = train(td, a.drones, gens, a.popsize, a.missions, a.seed, policy=a.policy,
                            reference=a.reference, fitness=a.fitness, sigma=a.sigma, threads=a.threads,
                            checkpoint=out / "checkpoint.json", x0=x0)
        train_s = time.perf_counter() - t0
        ev = evaluate_policy(theta, td, a.drones, a.eval_runs, seed=1_000_000 + a.seed, reference=a.reference,
                             threads=a.threads)
        result["policies"][str(td)] = {"theta": theta.tolist(), "history": hist, "train_seconds": train_s,
                                       "evaluation": ev}
        (out / "learn_planner.json").write_text(json.dumps(result, indent=1))
        print(f"t_d = {td:g} s: learned policy p_success {ev['p_success']:.3f} "
              f"[{ev['lo']:.3f}, {ev['hi']:.3f}] ({train_s:.0f} s of training)")
    result["planners"] = evaluate_planners(a.td, a.drones, a.eval_runs, seed=2_000_000 + a.seed,
                                           threads=a.threads or None)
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
