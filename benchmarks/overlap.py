"""Steps per second of a training run with and without ``--overlap`` (the envs collect the next
rollout while the learners update), one run at a time and several at once.

    .venv/bin/python benchmarks/overlap.py [--env mario-1-1] [--method novelty-pursuit] [--steps 2560]
        [--replay-start 320] [--together 2] [--repeats 2]

Each run is a fresh process: the env's preset (Table 3's Mario column on Mario) with the
overlap set on or off, replay from ``--replay-start`` transitions, so that every learner
replays within the budget, and one torch thread. No evaluation is made between the first
and the last. The runs go sequential, then overlapped, ``--repeats`` times, first one at a
time and then ``--together`` at once, as ``reproduce --workers N`` runs them; the total
steps/s of the runs at once is their sum. Measure on an otherwise idle machine: the ratio
of the two settings is what counts.
"""

from __future__ import annotations

import argparse
import subprocess
import sys

RUN = """
import dataclasses, sys, time
from novelty_pursuit import TrainConfig, train
from novelty_pursuit.config import with_preset
env, method, steps, replay_start, overlap = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
config = with_preset(TrainConfig(env=env, method=method, steps=steps, seed=0, eval_interval=10**9, eval_episodes=1,
                                 final_eval_episodes=1))
config = dataclasses.replace(config, overlap=overlap == "1", learner=dataclasses.replace(config.learner,
                                                                                    replay_start=replay_start))
start = time.perf_counter()
result = train(config, progress=False)
print(result.steps / (time.perf_counter() - start))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="mario-1-1")
    parser.add_argument("--method", default="novelty-pursuit")
    parser.add_argument("--steps", type=int, default=2560)
    parser.add_argument("--replay-start", type=int, default=320)
    parser.add_argument("--together", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()

    def runs(overlap: bool, count: int) -> list[float]:
        procs = [subprocess.Popen([sys.executable, "-c", RUN, args.env, args.method, str(args.steps),
                                   str(args.replay_start), "1" if overlap else "0"], stdout=subprocess.PIPE, text=True)
                 for _ in range(count)]
        return [float(p.communicate()[0].strip().splitlines()[-1]) for p in procs]

    print(f"{args.method} on {args.env}, {args.steps} steps a run, replay from {args.replay_start}")
    print("| runs at once | sequential steps/s | --overlap steps/s | ratio |\n|---|---|---|---|")
    for count in (1, args.together):
        seen = {False: [], True: []}
        for _ in range(args.repeats):
            for overlap in (False, True):
                seen[overlap].append(sum(runs(overlap, count)))
        mean = {k: sum(v) / len(v) for k, v in seen.items()}
        shown = {k: ", ".join(f"{x:.1f}" for x in v) for k, v in seen.items()}
        print(f"| {count} | {shown[False]} | {shown[True]} | {mean[True] / mean[False]:.2f} |")


if __name__ == "__main__":
    main()
