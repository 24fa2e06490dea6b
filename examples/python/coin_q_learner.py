"""A tabular Q-learner on temper/CoinGrasp-v0, written as the built-in S1 learner is (science
§4.2, Table V; temper's ``CoinLearner``): Q(s, a) over the 625 finger states × 3 actions, ε-greedy
on temper's seeded stream, Eq. 1 with α and γ, then a frozen greedy policy. Given a run's seed
it draws exactly what the built-in learner draws, so on the same scenes it makes the same
choices and gets the same returns, episode for episode.

    python coin_q_learner.py [--seed 7] [--episodes 30] [--greedy 3] [--epsilon 0.3]
"""

import argparse

import gymnasium as gym

import temper

ACTIONS = 3
# Which fingers each of Table I's actions moves: close finger 1, close finger 2, close both.
MOVES = ((True, False), (False, True), (True, True))


class QLearner:
    """The built-in S1 learner's choices and updates, on ``temper.PolicyRng``."""

    def __init__(self, run_seed, epsilon, alpha, gamma):
        self.q = [[0.0] * ACTIONS for _ in range(625)]
        self.rng = temper.PolicyRng(temper.coin_policy_seed(run_seed))
        self.epsilon, self.alpha, self.gamma = epsilon, alpha, gamma

    @staticmethod
    def state(fingers):
        return int(fingers[0]) * 25 + int(fingers[1])

    def greedy(self, row, allowed=(True, True, True)):
        """An action of highest Q among the allowed, ties broken uniformly on the stream."""
        if not any(allowed):
            allowed = (True, True, True)
        best = max(q for q, ok in zip(row, allowed) if ok)
        ties = [a for a in range(ACTIONS) if allowed[a] and row[a] == best]
        if not ties:
            return self.rng.below(ACTIONS)
        return ties[0] if len(ties) == 1 else ties[self.rng.below(len(ties))]

    def choose(self, s):
        if self.rng.random() < self.epsilon:
            return self.rng.below(ACTIONS)
        return self.greedy(self.q[s])

    def update(self, s, a, r, s2):
        target = r if s2 is None else r + self.gamma * max(self.q[s2])
        self.q[s][a] = (1.0 - self.alpha) * self.q[s][a] + self.alpha * target


def run(env, run_seed, episodes, greedy, epsilon, alpha, gamma):
    """Trains for `episodes`, then runs `greedy` greedy episodes; returns every episode's
    (phase, index, return)."""
    learner = QLearner(run_seed, epsilon, alpha, gamma)
    out = []
    for phase, count in (("train", episodes), ("greedy", greedy)):
        for index in range(count):
            seed = temper.coin_episode_seed(run_seed, phase, index)
            obs, info = env.reset(options={"episode_seed": seed})
            total = 0.0
            if not info["skipped"]:
                s, closed = learner.state(obs["fingers"]), info["closed"]
                while True:
                    if phase == "train":
                        a = learner.choose(s)
                    else:
                        # The frozen policy skips actions that would only push closed fingers.
                        allowed = [any(m and not c for m, c in zip(MOVES[a], closed))
                                   for a in range(ACTIONS)]
                        a = learner.greedy(learner.q[s], allowed)
                    obs, r, terminated, truncated, info = env.step(a)
                    s2, closed = learner.state(obs["fingers"]), info["closed"]
                    if phase == "train":
                        learner.update(s, a, r, None if terminated or truncated else s2)
                    total += r
                    if terminated or truncated:
                        break
                    s = s2
            out.append((phase, index, total))
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--seed", type=int, default=7, help="the experiment's seed")
    p.add_argument("--seed-index", type=int, default=0)
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--greedy", type=int, default=3)
    p.add_argument("--epsilon", type=float, default=temper.TABLE_V["epsilon"])
    a = p.parse_args()
    with gym.make("temper/CoinGrasp-v0") as env:
        for phase, index, total in run(
            env,
            temper.run_seed(a.seed, a.seed_index),
            a.episodes,
            a.greedy,
            a.epsilon,
            temper.TABLE_V["alpha"],
            temper.TABLE_V["gamma"],
        ):
            print(f"{phase} {index}: {total}")


if __name__ == "__main__":
    main()
