"""Train a stable-baselines3 agent on secplan's Gymnasium environment, then certify it exactly.

Needs the ``rl`` extra (``pip install -e '.[rl]'``: stable-baselines3 and PyTorch, CPU is enough).

Train (writes ``OUT/model.zip`` and ``OUT/training.json``; the defaults are the README's run on
``examples/goal_trap.toml``)::

    python examples/train_sb3.py --model examples/goal_trap.toml --attacker optimal --timesteps 100000 --out runs/sb3

Certify the trained network against the attacker's best response (exact, every cell)::

    secplan evaluate examples/goal_trap.toml --policy examples/train_sb3.py:greedy --json    # argmax action
    secplan evaluate examples/goal_trap.toml --policy examples/train_sb3.py:softmax --json   # its distribution

``greedy`` and ``softmax`` load ``runs/sb3/model.zip`` (or the file named by the environment
variable ``SECPLAN_SB3_MODEL``) on first use. The agent is PPO with an MLP on the one-hot
observation ``[row, column, automaton state]``; its reward is the Prop. 1 surrogate of secplan's
environment (``secplan/Sequence-v0`` etc., registered by ``secplan.reports.envs``), with SB3's own
constant discount. Training meets a fixed attacker (``--attacker``: ``none``, ``optimal`` -- the
exact solver's optimal attacker -- or a strategy directory); the certificate is against the
strongest attacker for the trained policy, whatever it met in training.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import gymnasium
import numpy as np

import secplan.reports.envs  # noqa: F401 - registers the secplan/... ids

DEFAULT_MODEL = Path("runs/sb3/model.zip")
ENV_IDS = {"surveillance": "secplan/Surveillance-v0", "sequence": "secplan/Sequence-v0"}


def make_env(model: str, attacker: str, max_steps: int, start: str) -> gymnasium.Env:
    if model in ENV_IDS:
        return gymnasium.make(ENV_IDS[model], attacker=attacker, max_steps=max_steps, start=start)
    return gymnasium.make("secplan/Controller-v0", model=model, attacker=attacker, max_steps=max_steps, start=start)


def train(model: str, attacker: str, timesteps: int, seed: int, out: Path, max_steps: int = 64,
          start: str = "random", gamma: float = 0.999) -> dict:
    """Train PPO on the environment and save it to ``out/model.zip``; returns the run record."""
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)  # a small MLP: more threads only contend
    env = make_env(model, attacker, max_steps, start)
    agent = PPO("MlpPolicy", env, seed=seed, gamma=gamma, n_steps=1024, batch_size=256, ent_coef=0.01,
                learning_rate=1e-3, verbose=0, device="cpu")
    t0 = time.perf_counter()
    agent.learn(total_timesteps=timesteps)
    seconds = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    agent.save(out / "model.zip")
    record = {"model": model, "attacker": attacker, "timesteps": timesteps, "seed": seed, "max_steps": max_steps,
              "start": start, "gamma": gamma, "algorithm": "PPO", "seconds": seconds}
    (out / "training.json").write_text(json.dumps(record, indent=2) + "\n")
    return record


_AGENT = None


def _agent():
    global _AGENT
    if _AGENT is None:
        from stable_baselines3 import PPO

        _AGENT = PPO.load(os.environ.get("SECPLAN_SB3_MODEL", str(DEFAULT_MODEL)), device="cpu")
    return _AGENT


def greedy(obs: np.ndarray) -> int:
    """The trained network's most likely action (``secplan evaluate --policy ...:greedy``)."""
    action, _ = _agent().predict(obs, deterministic=True)
    return int(action)


def softmax(obs: np.ndarray) -> np.ndarray:
    """The trained network's action distribution (``secplan evaluate --policy ...:softmax``)."""
    import torch

    agent = _agent()
    with torch.no_grad():
        tensor, _ = agent.policy.obs_to_tensor(obs)
        probs = agent.policy.get_distribution(tensor).distribution.probs[0]
    return probs.cpu().numpy().astype(np.float64)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", default="examples/goal_trap.toml", help="a case study, grid spec or PRISM-games file")
    p.add_argument("--attacker", default="optimal", help="none, optimal or a strategy directory")
    p.add_argument("--timesteps", type=int, default=100_000)
    p.add_argument("--max-steps", type=int, default=64, help="rounds per episode")
    p.add_argument("--gamma", type=float, default=0.999, help="PPO's discount")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=DEFAULT_MODEL.parent)
    args = p.parse_args(argv)
    record = train(args.model, args.attacker, args.timesteps, args.seed, args.out, args.max_steps, gamma=args.gamma)
    print(json.dumps(record))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
