"""Hashes of short runs, to check that a speed change leaves the numbers as they were.

    .venv/bin/python benchmarks/run_hashes.py [--acting-onednn] > before.txt
    # ... change the code ...
    .venv/bin/python benchmarks/run_hashes.py [--acting-onednn] | diff before.txt -

Each line hashes one run's training episodes, evaluations and final network parameters
(vanilla with replay off, ACER, bonus, novelty-pursuit), or an explore run's visit counts
and goal successes. Bit-level, so compare on one machine only. ``--acting-onednn`` runs
0.1.0's acting path: its hashes equal those of 0.1.0 itself (run this script with
``PYTHONPATH`` pointing at a 0.1.0 checkout's ``src`` to see).
"""

from __future__ import annotations

import argparse
import hashlib
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def digest(*objs) -> str:
    import numpy as np
    import torch

    h = hashlib.sha256()

    def feed(o):
        if isinstance(o, dict):
            for k in sorted(o):
                h.update(k.encode())
                feed(o[k])
        elif isinstance(o, torch.Tensor):
            h.update(o.detach().contiguous().numpy().tobytes())
        elif isinstance(o, np.ndarray):
            h.update(np.ascontiguousarray(o).tobytes())
        else:
            h.update(repr(o).encode())

    for o in objs:
        feed(o)
    return h.hexdigest()[:16]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--acting-onednn", action="store_true", help="0.1.0's acting path")
    args = parser.parse_args()

    from novelty_pursuit.exploration import ExploreConfig, explore
    from novelty_pursuit.learners.acer import ACERConfig
    from novelty_pursuit.train import TrainConfig, train

    def acer(**kw):
        if "acting_onednn" in ACERConfig.__dataclass_fields__:  # absent before 0.2.0 (always oneDNN)
            kw["acting_onednn"] = args.acting_onednn
        return ACERConfig(**kw)

    trains = {
        "a2c": TrainConfig(method="vanilla", steps=8000, seed=0, eval_interval=4000, eval_episodes=2,
                           acer=acer(replay_ratio=0.0)),
        "acer": TrainConfig(method="vanilla", steps=14000, seed=0, eval_interval=7000, eval_episodes=2,
                            acer=acer(replay_start=4000)),
        "bonus": TrainConfig(method="bonus", steps=8000, seed=1, eval_interval=4000, eval_episodes=2,
                             acer=acer(replay_start=4000)),
        "novelty-pursuit": TrainConfig(method="novelty-pursuit", steps=16000, seed=2, eval_interval=8000,
                                       eval_episodes=2, acer=acer(replay_start=4000)),
    }
    for name, config in trains.items():
        r = train(config, progress=False)
        print(name, digest([(e.step, e.env_index, e.episode_return, e.episode_length) for e in r.episodes],
                           [(v.step, v.returns) for v in r.evaluations],
                           {k: a.acer.model.state_dict() for k, a in r.agents.items()}))
    for method in ("novelty-pursuit", "novelty-pursuit-planning-oracle"):
        r = explore(ExploreConfig(method=method, steps=12000, seed=3, acer=acer()), progress=False)
        print("explore", method, digest(r.visits, r.goal_attempts, r.goal_successes))


if __name__ == "__main__":
    main()
