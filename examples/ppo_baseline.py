"""A PPO baseline (skrl, JAX backend) on the vector env, compared with the paper's planners.

    python examples/ppo_baseline.py --drones 6 26 --td 300 1200 --timesteps 2000 --envs 64 \\
        --eval-runs 2000 [--cmaes results/learn/learn_planner.json]

For each team size and target duration t_d: trains one policy shared by the team (a Gaussian
MLP over the flat team observation, one heading per drone) with skrl's PPO on
``vector_env(envs, drones=N, mission_time=t_d, observation="flat")`` for ``--timesteps``
vector steps (each ``--envs`` missions), with the default rewards; then plays its mean action
on ``--eval-runs`` fresh missions (seeds not used in training) and prints p_success with its
95% Wilson interval next to the coverage, connectivity and detect-then-deliver planners
(``simulate`` on as many runs) and, with ``--cmaes``, the CMA-ES policies of
examples/learn_planner.py (evaluated on the same team size). Needs ``pip install
'swarmscout[train]'``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import time
from pathlib import Path

import numpy as np

import swarmscout.env as senv
from swarmscout.metrics import wilson_interval

_spec = importlib.util.spec_from_file_location("learn_planner", Path(__file__).with_name("learn_planner.py"))
learn_planner = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(learn_planner)


def train(drones: int, td: float, timesteps: int, envs: int, seed: int, out: Path):
    """A skrl PPO agent trained on missions of ``td`` seconds; returns (policy, seconds)."""
    from skrl import config
    from skrl.agents.jax.ppo import PPO, PPO_CFG
    from skrl.envs.wrappers.jax import wrap_env
    from skrl.memories.jax import RandomMemory
    from skrl.trainers.jax import SequentialTrainer
    from skrl.utils import set_seed
    from skrl.utils.model_instantiators.jax import deterministic_model, gaussian_model

    config.jax.backend = "numpy"
    set_seed(seed)
    t0 = time.perf_counter()
    venv = senv.vector_env(envs, drones=drones, mission_time=td, observation="flat", action="unit")
    env = wrap_env(venv, wrapper="gymnasium", verbose=False)
    net = [{"name": "net", "input": "OBSERVATIONS", "layers": [128, 128], "activations": "tanh"}]
    spaces = dict(observation_space=env.observation_space, action_space=env.action_space, device=env.device)
    models = {"policy": gaussian_model(**spaces, clip_actions=True, initial_log_std=0.5, network=net, output="ACTIONS"),
              "value": deterministic_model(**spaces, network=net, output="ONE")}
    for m in models.values():
        m.init_state_dict(role="")
    rollouts = 128
    cfg = PPO_CFG(rollouts=rollouts, learning_epochs=4, mini_batches=4, learning_rate=3e-4, discount_factor=0.995,
                  entropy_loss_scale=0.0,
                  experiment={"directory": str(out / "skrl"), "experiment_name": f"ppo_{drones}_{td:g}"})
    agent = PPO(models=models, memory=RandomMemory(memory_size=rollouts, num_envs=env.num_envs, device=env.device),
                cfg=cfg, **spaces)
    SequentialTrainer(env=env, agents=agent, cfg={"timesteps": timesteps, "headless": True, "disable_progressbar": True,
                                                  "close_environment_at_exit": False}).train()
    return models["policy"], time.perf_counter() - t0


def evaluate(policy, drones: int, td: float, runs: int, seed: int, batch: int = 500) -> dict:
    """p_success(td) of the policy's mean action over ``runs`` fresh missions."""
    import jax.numpy as jnp

    k = 0
    for start in range(0, runs, batch):
        m = min(batch, runs - start)
        env = senv.vector_env(m, drones=drones, mission_time=td, observation="flat", action="unit")
        obs, _ = env.reset(seed=seed + start)
        notified, done = np.zeros(m, bool), np.zeros(m, bool)
        while not done.all():
            _, out = policy.act({"observations": jnp.asarray(obs)}, role="policy")
            obs, _, term, trunc, _ = env.step(np.clip(np.asarray(out["mean_actions"]), -1.0, 1.0))
            notified |= term & ~done
            done |= term | trunc
        k += int(notified.sum())
    lo, hi = wilson_interval(k, runs)
    return {"p_success": k / runs, "lo": float(lo), "hi": float(hi), "runs": runs}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--drones", type=int, nargs="+", default=[6, 26])
    ap.add_argument("--td", type=float, nargs="+", default=[300.0, 1200.0])
    ap.add_argument("--timesteps", type=int, default=2000, help="vector steps of training (each --envs missions)")
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--eval-runs", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cmaes", help="learn_planner.json of examples/learn_planner.py: its policies are compared too")
    ap.add_argument("--out", default="results/ppo")
    a = ap.parse_args(argv)
    cmaes = json.loads(Path(a.cmaes).read_text())["policies"] if a.cmaes else {}
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for n in a.drones:
        planners = learn_planner.evaluate_planners(a.td, n, a.eval_runs, seed=2_000_000 + a.seed)
        for td in a.td:
            policy, seconds = train(n, td, a.timesteps, a.envs, a.seed, out)
            row = {"drones": n, "t_d": td, "train_seconds": seconds,
                   "ppo": evaluate(policy, n, td, a.eval_runs, seed=1_000_000 + a.seed),
                   **{p: planners[p][td] for p in learn_planner.PLANNERS}}
            if str(td) in cmaes:
                row["cmaes"] = learn_planner.evaluate_policy(np.asarray(cmaes[str(td)]["theta"]), td, n, a.eval_runs,
                                                             seed=1_000_000 + a.seed)
            rows.append(row)
            (out / "ppo_baseline.json").write_text(json.dumps(rows, indent=1))
            print(json.dumps(row))
    cols = ["ppo", *learn_planner.PLANNERS, *(["cmaes"] if cmaes else [])]
    print("\n| drones | t_d (s) | " + " | ".join(cols) + " | training (s) |")
    print("| ---: | ---: | " + " | ".join("---" for _ in cols) + " | ---: |")
    for r in rows:
        cells = [learn_planner._cell(r[c]) if c in r else "n/a" for c in cols]
        print(f"| {r['drones']} | {r['t_d']:g} | " + " | ".join(cells) + f" | {r['train_seconds']:.0f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
