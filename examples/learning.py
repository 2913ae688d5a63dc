"""A policy through the Gymnasium env, then its data as a table for a force predictor.

    pip install -e '.[rl,export]'
    python examples/learning.py [OUT]

Nothing is trained: a scripted policy in the ``weights`` action mode (follow the person
a little more when they pull hard) runs three seeded episodes of map 3, each written as
``cocarry simulate`` writes one, and ``cocarry export`` turns them into one table with
the person's force 1 s ahead as the target column.
"""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium
import numpy as np

import cocarry.rl  # noqa: F401  (registers cocarry/CoCarry-v0)
from cocarry.files import fresh
from cocarry.io.export import export_runs


def policy(obs: dict[str, np.ndarray]) -> np.ndarray:
    """Residual weights (Δw_E, Δw_h): lean towards the person when they pull firmly."""
    pull = float(np.linalg.norm(obs["wrist_force"][:2]))
    return np.array([0.0, min(1.0, pull / 40.0)], dtype=np.float32)


def main(out: Path) -> None:
    env = gymnasium.make("cocarry/CoCarry-v0", scenario="paper3", action_mode="weights")
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        total, steps = 0.0, 0
        while True:
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            total += reward
            steps += 1
            if terminated or truncated:
                break
        folder = env.unwrapped.write(out / f"seed{seed}")
        m = env.unwrapped.result().metrics
        print(
            f"seed {seed}: {steps} steps, return {total:.1f}, {info['end_reason']}, "
            f"effort {m['human_effort_Ns']:.0f} N·s → {folder}"
        )
    env.close()
    path, episodes, rows = export_runs(out, "npz")
    data = np.load(path)
    print(f"{episodes} episodes, {rows} rows → {path}")
    print("columns:", ", ".join(data.files[:8]), "…", "human_fx_ahead, human_fy_ahead")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else fresh(Path("cocarry-learning")))
