"""Can pi_e learn the sphere task when its data holds every sphere? A diagnostic of pi_e's learner.

    .venv/bin/python benchmarks/sphere_learner_check.py [--seeds 0 2] [--steps 50000] [--noise 0.3]
        [--twin-critics] [--ddpg target_update=step value_bound=state ...]

Novelty-pursuit's run on ``fetch-reach-spheres`` as ``reproduce fig4`` trains it (pi_e's
settings, half the interactions, off-policy from all of them), except that pi_g's turns are
played by a scripted controller: each episode it flies to the remaining spheres in an order
drawn at random, with Gaussian action noise, so that pi_e's replay holds episodes with one,
two, three and four spheres. If pi_e then catches three or four in its final evaluation, the
learner can and the exploration data is what limits novelty-pursuit's pi_e (2 spheres on
average, docs/goal-envs.md); if not, the learner itself is the limit. Prints, per seed,
pi_e's final spheres and its test spheres every evaluation, and how many spheres the
scripted episodes caught.
"""

from __future__ import annotations

import argparse
import json


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 2])
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--noise", type=float, default=0.3, help="std of the scripted controller's action noise")
    parser.add_argument("--n-batches", type=int, default=40, help="DDPG updates per cycle (baselines: 40)")
    parser.add_argument("--twin-critics", action="store_true", help="TD3's changes to DDPG (DDPGConfig.twin_critics)")
    parser.add_argument("--ddpg", nargs="*", default=[], metavar="FIELD=VALUE",
                        help="more DDPGConfig fields for every learner, e.g. target_update=step value_bound=state")
    args = parser.parse_args()

    import numpy as np

    from novelty_pursuit.run import goal_exploration
    from novelty_pursuit.learners.ddpg import DDPGConfig
    from novelty_pursuit.envs.fetch_spheres import SPHERES
    from novelty_pursuit.goal_config import GoalTrainConfig
    from novelty_pursuit.run.train import train
    from novelty_pursuit.options import field_values

    caught = []

    def scripted_collect(self):
        """pi_g's turn played by the controller: no goal is pursued, so pi_g stores nothing."""
        n, rng = len(self.collector.envs), self.goal_rng
        order = [rng.permutation(len(SPHERES)) for _ in range(n)]

        def act(obs, achieved, desired):
            actions = np.zeros((n, self.adapter.action_dim))
            for i in range(n):
                left = [k for k in order[i] if obs[i, -len(SPHERES) + k] > 0.5]
                if left:
                    actions[i, :3] = np.clip(10 * (SPHERES[left[0]] - achieved[i]), -1, 1)
            return np.clip(actions + rng.normal(0, args.noise, actions.shape), -1, 1)

        batch, episodes = self.collector.collect(act)
        caught.extend(batch["spheres"].tolist())
        self._outcomes = [None] * n
        return ({**batch, "goals": np.zeros((n, self.adapter.goal_dim), np.float32), "has_goal": np.zeros(n, bool)},
                episodes)

    goal_exploration.GoalPursuitExplorer.collect = scripted_collect
    extra = field_values(DDPGConfig, args.ddpg)  # an unknown field is a KeyError: a benchmark, not the CLI
    for seed in args.seeds:
        caught.clear()
        config = GoalTrainConfig(env="fetch-reach-spheres", seed=seed, steps=args.steps,
                                 ddpg=DDPGConfig(n_batches=args.n_batches,
                                                 twin_critics=args.twin_critics, **extra))
        result = train(config, progress=False)
        summary = result.summary()
        print(json.dumps({"seed": seed, "n_batches": args.n_batches, "twin_critics": args.twin_critics, **extra,
                          "final_spheres": summary["final_spheres"],
                          "final_return": round(summary["final_return"], 3),
                          "test_spheres": [float(np.mean(e.spheres)) for e in result.evaluations],
                          "scripted_episodes_by_spheres": np.bincount(caught, minlength=5).tolist()}), flush=True)


if __name__ == "__main__":
    main()
