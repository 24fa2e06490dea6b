"""A small policy-gradient learner (REINFORCE with a running baseline, NumPy only, no
PyTorch) on temper/CoinGrasp-v0: a softmax policy over Table I's 3 actions with one
preference vector per finger state, trained on whole episodes.

    python coin_reinforce.py [--episodes 300] [--lr 0.1] [--seed 1]

It prints the mean return of every 25 episodes. Its draws come from NumPy's generator seeded
by --seed, and the scenes from the env's, so a run is reproducible.
"""

import argparse

import gymnasium as gym
import numpy as np

import temper  # noqa: F401  (registers temper/CoinGrasp-v0)


def softmax(z):
    e = np.exp(z - z.max())
    return e / e.sum()


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--lr", type=float, default=0.1)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    rng = np.random.default_rng(a.seed)
    theta = np.zeros((25, 25, 3))
    baseline, returns = 0.0, []
    with gym.make("temper/CoinGrasp-v0") as env:
        obs, info = env.reset(seed=a.seed)
        for episode in range(a.episodes):
            if episode:
                obs, info = env.reset()
            if info["skipped"]:
                continue
            steps, total = [], 0.0
            while True:
                i, j = obs["fingers"]
                pi = softmax(theta[i, j])
                action = int(rng.choice(3, p=pi))
                obs, reward, terminated, truncated, info = env.step(action)
                steps.append((i, j, action, pi))
                total += reward
                if terminated or truncated:
                    break
            # REINFORCE: every step's log-probability gradient, scaled by the episode's return
            # against the running baseline.
            advantage = total - baseline
            for i, j, action, pi in steps:
                grad = -pi
                grad[action] += 1.0
                theta[i, j] += a.lr * advantage * grad / len(steps)
            baseline += 0.05 * (total - baseline)
            returns.append(total)
            if len(returns) % 25 == 0:
                print(f"episodes {len(returns) - 24}–{len(returns)}: mean return "
                      f"{np.mean(returns[-25:]):.1f}")


if __name__ == "__main__":
    main()
