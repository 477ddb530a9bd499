"""A PPO baseline (skrl, JAX backend) on the vector env, compared with the paper's planners.

    python examples/learn_planner.py --drones 6 --td 300 1200 --generations 30 10 --out results/learn6
    python examples/learn_planner.py --drones 26 --td 300 2400 --generations 30 10 --out results/learn26
    python examples/ppo_baseline.py --drones 26 --td 300 --timesteps 192 --envs 32 --eval-runs 2000 \\
        --cmaes results/learn26/learn_planner.json --start cmaes --out results/ppo26
    python examples/ppo_baseline.py --drones 6 --td 300 1200 --timesteps 640 320 --envs 64 --eval-runs 2000 \\
        --cmaes results/learn6/learn_planner.json --reference detect_then_deliver --start reference --out results/ppo6

For each team size N and target duration t_d: trains one policy shared by the drones with
skrl's PPO on ``vector_env(envs, drones=N, mission_time=t_d)`` for ``--timesteps`` vector steps
(each ``--envs`` missions), with the default rewards; then plays its mean action on
``--eval-runs`` fresh missions (seeds not used in training) and prints p_success with its 95%
Wilson interval next to every built-in planner (``simulate`` on as many runs) and, with
``--cmaes``, the CMA-ES policies of examples/learn_planner.py for the same team size and t_d. Needs ``pip install
'swarmscout[train]'``.

What the PPO learns over (a plain MLP over the flat team observation did not reach the
planners):

- **one drone per sample.** ``PerDrone`` shows skrl the vector env as ``envs x N``
  environments, each the observation of one drone and its action; every drone gets the team's
  reward. PPO then trains one small policy that every drone runs on its own observation.
- **a direction, not an angle.** The action is a 2-D vector ``a`` and the drone steers
  ``atan2(a_y, a_x)``: no wrap at +-pi for the Gaussian to straddle.
- **a rotation-equivariant mean.** ``EquivariantPolicy``: the Gaussian's mean is a weighted sum
  of the vectors the drone observes (its heading, the unit vector to the base station, those
  two turned by 90 degrees, each neighbour's relative position and heading); the weights are
  the CMA-ES policy's linear function of ``(1, knows, route, hops, time left)`` plus a small
  MLP of rotation-invariant scalars (dot and cross products of those vectors, distances, the
  flags). The MLP's last layer starts at zero, so that the PPO starts exactly at the linear
  weights: the CMA-ES policy (``--start cmaes``, a warm start), "follow the reference planner"
  (``--start reference``: the heading that ``--reference`` would fly is one more observed
  vector), or "fly on" (``--start fly-on``).
- **or the extended CMA-ES policy itself.** With ``--start cmaes`` and a policy of
  ``learn_planner.py --policy extended`` or ``late``, the Gaussian's mean is that policy's
  direction normalised to unit length, and PPO trains its weights (``ExtendedPolicy``).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import time
from pathlib import Path

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

import swarmscout.env as senv
from swarmscout.metrics import wilson_interval
from swarmscout.scenario import PLANNERS

_spec = importlib.util.spec_from_file_location("learn_planner", Path(__file__).with_name("learn_planner.py"))
learn_planner = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(learn_planner)


class PerDrone(VectorEnv):
    """The vector env seen one drone at a time: ``num_envs x N`` environments whose observation
    is one drone's (D,) and whose action is a 2-D direction (the drone steers its angle). The
    reward and the end of an episode are the team's, repeated for each of its drones. With
    ``reference``, each drone also observes the heading its scenario's planner would fly now,
    as ``(cos, sin)`` after its D features."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, venv: senv.SearchVectorEnv, reference: bool = False) -> None:
        self.venv = venv
        self.reference = reference
        self.drones = venv.spec_.drones
        self.num_envs = venv.num_envs * self.drones
        self.render_mode = None
        team = venv.single_observation_space
        low, high = team.low[0], team.high[0]
        if reference:
            low, high = np.concatenate([low, [-1, -1]]), np.concatenate([high, [1, 1]])
        self.single_observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self.single_action_space = spaces.Box(-np.inf, np.inf, (2,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.num_envs, len(low)), np.float32)
        self.action_space = spaces.Box(-np.inf, np.inf, (self.num_envs, 2), np.float32)

    def _obs(self, obs: np.ndarray, info: dict) -> np.ndarray:
        obs = obs.reshape(self.num_envs, -1)
        if not self.reference:
            return obs
        p = info["planner_headings"].reshape(self.num_envs, 1)
        return np.concatenate([obs, np.cos(p), np.sin(p)], axis=1, dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        obs, info = self.venv.reset(seed=seed, options=options)
        return self._obs(obs, info), info

    def step(self, actions):
        a = np.asarray(actions, np.float64).reshape(self.venv.num_envs, self.drones, 2)
        obs, r, term, trunc, info = self.venv.step(np.arctan2(a[..., 1], a[..., 0]))
        rep = lambda x: np.repeat(x, self.drones)  # noqa: E731
        return self._obs(obs, info), rep(r), rep(term), rep(trunc), info


def per_drone_env(envs: int, drones: int, td: float, reference: str | None, threads: int = 0) -> PerDrone:
    """``PerDrone`` over ``envs`` missions of ``td`` seconds; ``reference`` the planner whose
    heading the drones observe (the scenario's planner), or None; ``threads`` the engine's."""
    return PerDrone(learn_planner.mission_env(envs, drones, td, reference, threads), reference=bool(reference))


def start_theta(cmaes: np.ndarray | None, reference: bool) -> np.ndarray:
    """The policy's linear weights to start from (24 of the CMA-ES policy, then 5 for the
    reference heading): the CMA-ES policy if given, else "follow the reference" with a
    reference, else "fly on". An extended CMA-ES policy's weights are taken as they are."""
    if cmaes is not None and learn_planner.is_extended(len(cmaes)):
        return np.array(cmaes, float)
    theta = np.zeros(N_THETA)
    if cmaes is not None:
        theta[:24] = cmaes
    elif reference:
        theta[24] = 1.0
    else:
        theta[:24] = learn_planner.initial_theta()
    return theta


N_THETA = 24 + 5


def make_models(obs_space, act_space, device, theta: np.ndarray, hidden: int, initial_log_std: float,
                geometry: tuple[float, float] | None = None):
    """The skrl models: the equivariant Gaussian policy (its linear weights at ``theta``, see
    ``start_theta``; the MLP's output at zero), or with the 40 to 52 weights of an extended
    CMA-ES policy (see ``learn_planner.extended_layout``) that policy, its weights trained; and an MLP value function over the drone's
    observation. An observation of 13 + 7 K features holds the reference heading last."""
    import flax.linen as nn
    import jax.numpy as jnp
    from skrl.models.jax import DeterministicMixin, GaussianMixin, Model

    k = (obs_space.shape[0] - 11) // 7
    reference = (obs_space.shape[0] - 11) % 7 == 2
    theta = jnp.asarray(theta, jnp.float32)

    def invariants(o):
        """The vectors a drone observes and the rotation-invariant scalars the weights see."""
        b = o.shape[0]
        h = o[:, 2:4]
        bs = o[:, 4:6]
        dist = jnp.linalg.norm(bs, axis=-1, keepdims=True)
        ubs = jnp.where(dist > 0, bs / jnp.maximum(dist, 1e-9), 0.0)
        perp = lambda v: jnp.stack([-v[:, 1], v[:, 0]], -1)  # noqa: E731
        dot = lambda u, v: (u * v).sum(-1, keepdims=True)  # noqa: E731
        cross = lambda u, v: u[..., :1] * v[..., 1:] - u[..., 1:] * v[..., :1]  # noqa: E731
        s = jnp.concatenate([jnp.ones((b, 1)), o[:, 6:10]], -1)  # (1, knows, route, hops, time left)
        nb = o[:, 11:11 + 7 * k].reshape(b, k, 7)
        ref = o[:, 11 + 7 * k:] if reference else jnp.zeros((b, 2))
        mask = nb[..., 0:1]
        own = jnp.concatenate([o[:, 6:11], dist, dot(h, ubs), cross(h, ubs), mask.mean(1), dot(h, ref),
                               cross(h, ref)], -1)
        r, u = nb[..., 1:3], nb[..., 3:5]
        hk = jnp.broadcast_to(h[:, None, :], r.shape)
        rn = jnp.linalg.norm(r, axis=-1, keepdims=True)
        per_nb = jnp.concatenate([jnp.broadcast_to(own[:, None, :], (b, k, own.shape[1])), nb[..., 5:7], rn,
                                  dot(r, hk), cross(hk, r), dot(u, hk), cross(hk, u)], -1) * mask
        sk = jnp.concatenate([jnp.broadcast_to(s[:, None, :], (b, k, 5)), nb[..., 5:7]], -1)
        return h, ubs, ref, perp, s, sk, mask, r, u, own, per_nb

    class EquivariantPolicy(GaussianMixin, Model):
        def __init__(self, observation_space, action_space, device=None, **kwargs):
            Model.__init__(self, observation_space=observation_space, action_space=action_space, device=device,
                           **kwargs)
            GaussianMixin.__init__(self, clip_actions=False, clip_log_std=True, min_log_std=-5.0, max_log_std=1.0)

        @nn.compact
        def __call__(self, inputs, role=""):
            o = inputs["observations"]
            h, ubs, ref, perp, s, sk, mask, r, u, own, per_nb = invariants(o)
            zero = nn.initializers.zeros
            g = nn.Dense(5, kernel_init=zero)(nn.tanh(nn.Dense(hidden)(nn.tanh(nn.Dense(hidden)(own)))))
            gk = nn.Dense(2, kernel_init=zero)(nn.tanh(nn.Dense(hidden)(nn.tanh(nn.Dense(hidden)(per_nb)))))
            a = s @ theta[0:5] + g[:, 0]
            bb = s @ theta[5:10] + g[:, 1]
            c = (sk @ theta[10:17])[..., None] + gk[..., 0:1]
            d = (sk @ theta[17:24])[..., None] + gk[..., 1:2]
            v = (a[:, None] * h + bb[:, None] * ubs + g[:, 2:3] * perp(h) + g[:, 3:4] * perp(ubs)
                 + (s @ theta[24:29] + g[:, 4])[:, None] * ref + (mask * (c * r + d * u)).sum(1))
            log_std = self.param("log_std", lambda _: jnp.full((2,), initial_log_std, jnp.float32))
            return v, {"log_std": log_std}

    class Value(DeterministicMixin, Model):
        def __init__(self, observation_space, action_space, device=None, **kwargs):
            Model.__init__(self, observation_space=observation_space, action_space=action_space, device=device,
                           **kwargs)
            DeterministicMixin.__init__(self, clip_actions=False)

        @nn.compact
        def __call__(self, inputs, role=""):
            o = inputs["observations"]
            *_, own, per_nb = invariants(o)
            x = jnp.concatenate([o, per_nb.sum(1)], -1)
            x = nn.tanh(nn.Dense(2 * hidden)(nn.tanh(nn.Dense(2 * hidden)(x))))
            return nn.Dense(1)(x), {}

    class ExtendedPolicy(GaussianMixin, Model):
        """The extended CMA-ES policy of examples/learn_planner.py, its weights trainable from
        ``theta``; the mean is its direction normalised to unit length, so that the Gaussian's
        standard deviation is an angle (in rad, for small ones) whatever the weights' scale."""

        def __init__(self, observation_space, action_space, device=None, **kwargs):
            Model.__init__(self, observation_space=observation_space, action_space=action_space, device=device,
                           **kwargs)
            GaussianMixin.__init__(self, clip_actions=False, clip_log_std=True, min_log_std=-5.0, max_log_std=1.0)

        @nn.compact
        def __call__(self, inputs, role=""):
            w = self.param("theta", lambda _: theta)
            v = learn_planner.extended_direction(w, inputs["observations"], reference, xp=jnp, geometry=geometry)
            v = v / jnp.maximum(jnp.linalg.norm(v, axis=-1, keepdims=True), 1e-6)
            log_std = self.param("log_std", lambda _: jnp.full((2,), initial_log_std, jnp.float32))
            return v, {"log_std": log_std}

    extended = learn_planner.is_extended(theta.shape[0])
    models = {"policy": (ExtendedPolicy if extended else EquivariantPolicy)(obs_space, act_space, device),
              "value": Value(obs_space, act_space, device)}
    for m in models.values():
        m.init_state_dict(role="")
    return models


def train(drones: int, td: float, timesteps: int, envs: int, seed: int, out: Path, theta: np.ndarray,
          reference: str | None = None, hidden: int = 32, initial_log_std: float = -0.5, rollouts: int = 64,
          learning_rate: float = 3e-4, threads: int = 0, log=print):
    """A skrl PPO agent trained on missions of ``td`` seconds, one drone per sample, from the
    linear weights ``theta``; returns (policy, seconds, the training missions' outcomes)."""
    from skrl import config
    from skrl.agents.jax.ppo import PPO, PPO_CFG
    from skrl.envs.wrappers.jax import wrap_env
    from skrl.memories.jax import RandomMemory
    from skrl.trainers.jax import SequentialTrainer
    from skrl.utils import set_seed

    config.jax.backend = "numpy"
    set_seed(seed)
    t0 = time.perf_counter()
    per = per_drone_env(envs, drones, td, reference, threads)
    env = wrap_env(per, wrapper="gymnasium", verbose=False)
    spaces_ = dict(observation_space=env.observation_space, action_space=env.action_space, device=env.device)
    models = make_models(env.observation_space, env.action_space, env.device, theta, hidden, initial_log_std,
                         learn_planner.return_geometry(drones, td))
    cfg = PPO_CFG(rollouts=rollouts, learning_epochs=4, mini_batches=8, learning_rate=learning_rate, discount_factor=0.995,
                  gae_lambda=0.95, entropy_loss_scale=0.0, ratio_clip=0.2, value_clip=0.2, grad_norm_clip=0.5,
                  experiment={"directory": str(out / "skrl"), "experiment_name": f"ppo_{drones}_{td:g}",
                              "write_interval": 0, "checkpoint_interval": 0})
    agent = PPO(models=models, memory=RandomMemory(memory_size=rollouts, num_envs=env.num_envs, device=env.device),
                cfg=cfg, **spaces_)
    # the training missions' outcomes: how many ended, how many of them notified the base station
    outcomes = {"ended": 0, "notified": 0}
    step = per.venv.step

    def counting_step(actions):
        res = step(actions)
        outcomes["ended"] += int(np.sum(res[2] | res[3]))
        outcomes["notified"] += int(np.sum(res[2]))
        return res

    per.venv.step = counting_step
    SequentialTrainer(env=env, agents=agent, cfg={"timesteps": timesteps, "headless": True, "disable_progressbar": True,
                                                  "close_environment_at_exit": False}).train()
    per.venv.step = step
    seconds = time.perf_counter() - t0
    log(f"{drones} drones, t_d {td:g} s: {timesteps} x {envs} env-steps in {seconds:.0f} s; "
        f"{outcomes['notified']} of {outcomes['ended']} training missions notified")
    return models["policy"], seconds, outcomes


def policy_actions(policy, obs: np.ndarray) -> np.ndarray:
    """The policy's mean action (a 2-D direction per drone) for ``PerDrone`` observations."""
    import jax.numpy as jnp

    _, out = policy.act({"observations": jnp.asarray(obs)}, role="policy")
    return np.asarray(out["mean_actions"])


def evaluate(policy, drones: int, td: float, runs: int, seed: int, reference: str | None = None,
             batch: int = 500, threads: int = 0) -> dict:
    """p_success(td) of the policy's mean action over ``runs`` fresh missions."""
    k = 0
    for start in range(0, runs, batch):
        m = min(batch, runs - start)
        env = per_drone_env(m, drones, td, reference, threads)
        obs, _ = env.reset(seed=seed + start)
        notified, done = np.zeros(m, bool), np.zeros(m, bool)
        while not done.all():
            obs, _, term, trunc, _ = env.step(policy_actions(policy, obs))
            term, trunc = term[::drones], trunc[::drones]
            notified |= term & ~done
            done |= term | trunc
        k += int(notified.sum())
    lo, hi = wilson_interval(k, runs)
    return {"p_success": k / runs, "lo": float(lo), "hi": float(hi), "runs": runs}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--drones", type=int, nargs="+", default=[6, 26])
    ap.add_argument("--td", type=float, nargs="+", default=[300.0, 1200.0])
    ap.add_argument("--timesteps", type=int, nargs="+", default=[300],
                    help="vector steps of training (each --envs missions), one value per t_d (the last one repeats)")
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--eval-runs", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cmaes", nargs="*", default=[],
                    help="learn_planner.json files of examples/learn_planner.py (one per team size): their policies "
                         "are compared, and with --start cmaes the PPO starts from them")
    ap.add_argument("--reference", choices=PLANNERS, help="a built-in planner whose heading every drone observes")
    ap.add_argument("--start", choices=("cmaes", "reference", "fly-on"), default="cmaes",
                    help="the policy's starting point: the CMA-ES policy, following --reference, or flying on")
    ap.add_argument("--log-std", type=float, default=-0.5, help="the Gaussian's initial log standard deviation")
    ap.add_argument("--lr", type=float, default=3e-4, help="PPO learning rate")
    ap.add_argument("--threads", type=int, default=0, help="engine threads (0: every core)")
    ap.add_argument("--out", default="results/ppo")
    a = ap.parse_args(argv)
    if a.start == "reference" and not a.reference:
        ap.error("--start reference: needs --reference PLANNER")
    cmaes: dict[int, dict] = {}
    cmaes_ref: dict[int, str | None] = {}  # the reference planner an extended CMA-ES policy observes
    for f in a.cmaes:
        saved = json.loads(Path(f).read_text())
        cmaes[int(saved["drones"])] = saved["policies"]
        cmaes_ref[int(saved["drones"])] = saved.get("reference")
        if a.start == "cmaes" and saved.get("reference") and saved["reference"] != a.reference:
            ap.error(f"--start cmaes: the CMA-ES policy in {f} observes --reference {saved['reference']}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for n in a.drones:
        planners = learn_planner.evaluate_planners(a.td, n, a.eval_runs, seed=2_000_000 + a.seed, planners=PLANNERS,
                                                   threads=a.threads or None)
        for i, td in enumerate(a.td):
            saved = cmaes.get(n, {}).get(str(td))
            if a.start == "cmaes" and not saved:
                ap.error(f"--start cmaes: no CMA-ES policy for {n} drones and t_d = {td:g} s in --cmaes")
            theta = start_theta(np.asarray(saved["theta"]) if a.start == "cmaes" else None, a.start == "reference")
            steps = a.timesteps[min(i, len(a.timesteps) - 1)]
            policy, seconds, outcomes = train(n, td, steps, a.envs, a.seed, out, theta, a.reference,
                                              initial_log_std=a.log_std, learning_rate=a.lr, threads=a.threads)
            row = {"drones": n, "t_d": td, "train_seconds": seconds, "timesteps": steps, "envs": a.envs,
                   "start": a.start, "reference": a.reference, "log_std": a.log_std, "training_missions": outcomes,
                   "lr": a.lr, "ppo": evaluate(policy, n, td, a.eval_runs, seed=1_000_000 + a.seed,
                                               reference=a.reference, threads=a.threads),
                   **{p: planners[p][td] for p in PLANNERS}}
            if saved:
                row["cmaes"] = learn_planner.evaluate_policy(np.asarray(saved["theta"]), td, n, a.eval_runs,
                                                             seed=1_000_000 + a.seed, reference=cmaes_ref.get(n),
                                                             threads=a.threads)
                row["cmaes_train_seconds"] = saved["train_seconds"]
            rows.append(row)
            (out / "ppo_baseline.json").write_text(json.dumps(rows, indent=1))
            print(json.dumps(row), flush=True)
    cols = ["ppo", *PLANNERS, "cmaes"]
    print("\n| drones | t_d (s) | " + " | ".join(cols) + " | training (s) |")
    print("| ---: | ---: | " + " | ".join("---" for _ in cols) + " | ---: |")
    for r in rows:
        cells = [learn_planner._cell(r[c]) if c in r else "n/a" for c in cols]
        extra = f" + {r['cmaes_train_seconds']:.0f} (CMA-ES)" if r["start"] == "cmaes" else ""
        print(f"| {r['drones']} | {r['t_d']:g} | " + " | ".join(cells) + f" | {r['train_seconds']:.0f}{extra} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
