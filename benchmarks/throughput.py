"""Throughput of novelty-pursuit's training against Stable-Baselines3 and against the
compute floor, measured side by side in one run on one machine.

    .venv/bin/pip install -e ".[bench]"        # stable-baselines3, pyinstrument
    .venv/bin/python benchmarks/throughput.py [--steps 20000] [--out benchmarks/results]
    .venv/bin/python benchmarks/throughput.py --env mario-1-1 --steps 32000 \
        --runs ours-acer,ours-bonus,ours-novelty-pursuit,sb3-a2c,grid2-novelty-pursuit   # Table 2's rows

Every measurement runs in a fresh subprocess (clean peak memory, no shared caches), on
Empty Room (or ``--env``), that env's preset (4 envs on a maze, Table 3's 8 on Mario),
rollouts of 20 steps, 1 PyTorch thread. Rows:

- env (single) / env (4, vector): random actions, the observation touched.
- ours A2C-equivalent: vanilla ACER with replay off (``--replay-ratio 0``).
- ours ACER: vanilla ACER with replay (Table 3).
- ours bonus: the same with RND's bonus in its rewards (A.5).
- ours novelty-pursuit: pi_g + pi_e + RND + queue.
- SB3 A2C: Stable-Baselines3's A2C, the same network (on a maze MazeNet's torso: CNN,
  coordinates and direction, 256 hidden units; on Mario PixelNet's: the Nature CNN and the
  tile, 512 units), policy and value heads, the same envs and wrappers, n_steps 20, RMSProp.

- two ... runs at once (``grid2-*``, on request): two runs of one method side by side, the
  way ``reproduce table2 --workers 2`` runs; steps/s is both runs' steps over the longer wall.

Each of our rows also times one ACER update as the run made them (its recorded calls, batch
shapes and counts) in float32 and in bfloat16 (``--precision``), on the same machine in the same
run. On Mario 32K steps or more let both replays run (pi_g's fills from pi_g's turns alone).

Evaluation episodes are not training throughput: their time is left out of our rows' wall
(one episode at the start and one at the end; on Mario up to 800 steps each). "replays at
capacity" is the memory our replays' arrays hold once full (NumPy allocates them whole; the
pages count in RSS as they fill), so a long run's peak RSS is about the measured peak plus
what of it is not filled yet.

For each of our runs, the *compute floor* replays the same network calls at the same
batch sizes (acting forward passes, ACER updates, RND scoring and updates) in a tight loop
without environments or bookkeeping: we count calls per (kind, batch shape) during the run
and time a sample of each kind afterwards. "env share" is the time inside the vector env's
``step`` over the run's wall time; "wall / (env + floor)" sets the wall against the env's
time and the floor's together, the floor of a run whose emulator is half its time (Mario).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
RUNS = ("env-single", "env-vector", "ours-a2c", "ours-acer", "ours-bonus",
        "ours-novelty-pursuit", "sb3-a2c")
# on request only (--runs): our runs with the envs in worker processes (--vector-env subprocess);
# their peak RSS is the main process's, each worker holding one env besides
SUBPROCESS_RUNS = ("ours-acer-subprocess", "ours-novelty-pursuit-subprocess")
# on request only: each of the three methods as two runs at once, the way reproduce's --workers 2
# grids run Table 2; the row's steps/s is the two runs' steps over the longer wall
GRID_RUNS = ("grid2-acer", "grid2-bonus", "grid2-novelty-pursuit")


def peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# --- environment stepping -----------------------------------------------------------------


def _num_envs(env: str) -> int:
    from novelty_pursuit.learners.acer import ACERConfig
    from novelty_pursuit.registry import env_preset

    return env_preset(env).get("learner", {}).get("num_envs", ACERConfig().num_envs)


def bench_env_single(steps: int, env_name: str = "empty-room") -> dict:
    import numpy as np

    from novelty_pursuit.envs import resolve_task

    env = resolve_task(env_name).make_env()
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    touched = 0
    start = time.perf_counter()
    for action in rng.integers(0, env.action_space.n, size=steps):
        obs, _, terminated, truncated, _ = env.step(int(action))
        touched += int(obs["image"][3, 3, 0]) + int(obs["achieved_goal"][0])
        if terminated or truncated:
            env.reset()
    wall = time.perf_counter() - start
    return {"steps": steps, "wall_s": wall, "env_s": wall}


def bench_env_vector(steps: int, env_name: str = "empty-room") -> dict:
    import numpy as np

    from novelty_pursuit.envs import resolve_task

    n = _num_envs(env_name)
    envs = resolve_task(env_name).make_vector_env(n)
    rng = np.random.default_rng(0)
    envs.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps // n):
        obs, *_ = envs.step(rng.integers(0, envs.single_action_space.n, size=n))
        _ = obs["image"].sum() + obs["achieved_goal"].sum()
    wall = time.perf_counter() - start
    return {"steps": steps // n * n, "wall_s": wall, "env_s": wall}


# --- our training runs, instrumented --------------------------------------------------------


class CallRecorder:
    """Counts network calls per (kind, input shapes) and keeps one example of each, so the
    compute floor can replay them."""

    def __init__(self):
        self.counts: dict[tuple, int] = defaultdict(int)
        self.examples: dict[tuple, tuple] = {}
        self.env_time = 0.0

    def wrap(self, owner, name: str, kind: str):
        original = getattr(owner, name)
        recorder = self

        def wrapper(self_, *args, **kwargs):
            key = (kind, _shape_signature(args))
            recorder.counts[key] += 1
            if key not in recorder.examples:
                recorder.examples[key] = (self_, original, _copy(args), kwargs)
            return original(self_, *args, **kwargs)

        setattr(owner, name, wrapper)

    def wrap_env_step(self, owner):
        original = owner.step
        recorder = self

        def step(self_, actions):
            start = time.perf_counter()
            out = original(self_, actions)
            recorder.env_time += time.perf_counter() - start
            return out

        owner.step = step

    def floor_seconds(self, min_time: float = 0.2) -> dict[str, float]:
        """Estimated time of all recorded calls in a tight loop, per kind."""
        per_kind: dict[str, float] = defaultdict(float)
        for key, (instance, fn, args, kwargs) in self.examples.items():
            reps, elapsed = 0, 0.0
            start = time.perf_counter()
            while elapsed < min_time or reps < 3:  # the calls do not modify their inputs
                fn(instance, *args, **kwargs)
                reps += 1
                elapsed = time.perf_counter() - start
            per_kind[key[0]] += elapsed / reps * self.counts[key]
        return dict(per_kind)

    def ms_per_update(self, kind: str = "acer update", min_time: float = 0.2) -> dict[str, float]:
        """The mean time of one recorded ``kind`` call (weighted by the run's counts) with the
        learner at each precision (``--precision``: its config and its convolutions' memory
        format switched), so that both come from the same calls on the same machine."""
        import dataclasses

        import torch

        from novelty_pursuit.learners.networks import PRECISIONS, for_precision

        out = {}
        calls = [(key, example) for key, example in self.examples.items() if key[0] == kind]
        for precision in PRECISIONS:
            total = count = 0.0
            for key, (learner, fn, args, kwargs) in calls:
                was = learner.config
                learner.config = dataclasses.replace(was, precision=precision)
                for model in (learner.model, learner.average_model):
                    for_precision(model, precision)
                    if precision == "fp32":
                        for layer in model.modules():
                            if isinstance(layer, torch.nn.Conv2d):
                                layer.to(memory_format=torch.contiguous_format)
                reps, start = 0, time.perf_counter()
                while time.perf_counter() - start < min_time or reps < 3:
                    fn(learner, *args, **kwargs)
                    reps += 1
                total += (time.perf_counter() - start) / reps * self.counts[key]
                count += self.counts[key]
                learner.config = was
            if count:
                out[precision] = 1000 * total / count
        return out


def _shape_signature(args) -> tuple:
    import numpy as np
    import torch

    def sig(x):
        if isinstance(x, (np.ndarray, torch.Tensor)):
            return tuple(x.shape)
        if isinstance(x, dict):
            return tuple(sorted((k, sig(v)) for k, v in x.items()))
        return type(x).__name__

    return tuple(sig(a) for a in args)


def _copy(args):
    import copy

    return copy.deepcopy(args)


def bench_ours(method: str, steps: int, env: str = "empty-room",
               vector_env: str = "sync") -> dict:
    import dataclasses

    import gymnasium

    import numpy as np

    from novelty_pursuit.config import with_preset
    from novelty_pursuit.envs.vector import SubprocessVectorEnv
    from novelty_pursuit.learners.acer import ACER
    from novelty_pursuit.pursuit.novelty import RND
    from novelty_pursuit.run.driver import TrainConfig, train

    # warm-up: first-use costs (torch.optim's lazy imports, the view cache) are not throughput
    train(with_preset(TrainConfig(env=env, method="vanilla" if method in ("a2c", "acer") else method, steps=160,
                                  seed=1, eval_episodes=1)), progress=False)
    recorder = CallRecorder()
    recorder.wrap(ACER, "update", "acer update")
    recorder.wrap(ACER, "action_probs", "acting forward")
    recorder.wrap(RND, "novelty", "rnd forward")
    recorder.wrap(RND, "update", "rnd update")
    recorder.wrap_env_step(gymnasium.vector.SyncVectorEnv if vector_env == "sync" else SubprocessVectorEnv)
    eval_time = [0.0]
    from novelty_pursuit.run import acer_training

    evaluate = acer_training.Evaluator.__call__

    def timed_evaluation(self, *args):
        start = time.perf_counter()
        out = evaluate(self, *args)
        eval_time[0] += time.perf_counter() - start
        return out

    acer_training.Evaluator.__call__ = timed_evaluation
    # evaluation episodes are not training throughput: one episode at the start and the end, timed apart
    config = with_preset(TrainConfig(env=env, method="vanilla" if method in ("a2c", "acer") else method, steps=steps,
                                     seed=0, eval_interval=10**9, eval_episodes=1, final_eval_episodes=1,
                                     vector_env=vector_env))
    # replay from a quarter of the run on, so that a short run measures replay's updates (the paper's
    # 40,000 transitions come after a 20K-step run's end)
    config.learner = dataclasses.replace(config.learner, replay_ratio=0.0 if method == "a2c" else config.learner.replay_ratio,
                                      replay_start=min(config.learner.replay_start, steps // 4))
    start = time.perf_counter()
    result = train(config, progress=False)
    wall = time.perf_counter() - start - eval_time[0]
    rss = peak_rss_mib()
    replays = {id(a.replay): a.replay for a in result.agents.values() if a.replay is not None}.values()
    # once full: what a replay's own rollouts take (pi_e's borrowed share lies in pi_g's replay)
    capacity = sum(sum(v.nbytes for v in r._storage.values()) * (1 - np.mean(r._lent[: r._size] >= 0))
                   for r in replays) / 2**20
    floor = recorder.floor_seconds()
    return {"steps": result.steps, "wall_s": wall, "env_s": recorder.env_time, "floor_s": sum(floor.values()),
            "floor_parts": floor, "peak_rss_mib": rss, "replay_capacity_mib": capacity,
            "update_ms": recorder.ms_per_update(), "precision": config.learner.precision}


# --- Stable-Baselines3 ----------------------------------------------------------------------


def bench_sb3_a2c(steps: int, env_name: str = "empty-room") -> dict:
    import gymnasium
    import torch
    from stable_baselines3 import A2C
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
    from stable_baselines3.common.vec_env import DummyVecEnv
    from torch import nn

    from novelty_pursuit.envs import resolve_task

    torch.set_num_threads(1)
    task = resolve_task(env_name)

    class MazeTorso(BaseFeaturesExtractor):
        """MazeNet's torso: the same CNN over the 7x7x3 image, coordinates and one-hot
        direction, one 256-unit layer; SB3 adds the policy and value heads on top."""

        def __init__(self, observation_space):
            super().__init__(observation_space, features_dim=256)
            self.cnn = nn.Sequential(nn.Conv2d(3, 16, 2), nn.ReLU(), nn.MaxPool2d(2), nn.Conv2d(16, 32, 2), nn.ReLU(),
                                     nn.Conv2d(32, 64, 2), nn.ReLU(), nn.Flatten())
            self.torso = nn.Sequential(nn.Linear(64 + 2 + 4, 256), nn.ReLU())

        def forward(self, obs):
            image = obs["image"]
            if image.shape[1] != 3:  # SB3 may or may not have transposed to channels first
                image = image.permute(0, 3, 1, 2)
            direction = obs["direction"].reshape(len(image), -1)  # one-hot from SB3's preprocessing
            return self.torso(torch.cat([self.cnn(image), obs["achieved_goal"] / 18.0, direction], dim=1))

    env_time = [0.0]
    original = DummyVecEnv.step_wait

    def timed(self):
        start = time.perf_counter()
        out = original(self)
        env_time[0] += time.perf_counter() - start
        return out

    class PixelTorso(BaseFeaturesExtractor):
        """PixelNet's torso: the Nature CNN over the 84x84x4 stack (SB3 scales it to [0, 1])
        and the tile's coordinates, one 512-unit layer."""

        def __init__(self, observation_space):
            super().__init__(observation_space, features_dim=512)
            self.cnn = nn.Sequential(nn.Conv2d(4, 32, 8, stride=4), nn.ReLU(), nn.Conv2d(32, 64, 4, stride=2),
                                     nn.ReLU(), nn.Conv2d(64, 64, 3, stride=1), nn.ReLU(), nn.Flatten())
            self.register_buffer("scale", torch.as_tensor(observation_space["achieved_goal"].high, dtype=torch.float32))
            self.torso = nn.Sequential(nn.Linear(3136 + 2, 512), nn.ReLU())

        def forward(self, obs):
            image = obs["image"]
            if image.shape[1] != 4:
                image = image.permute(0, 3, 1, 2)
            return self.torso(torch.cat([self.cnn(image), obs["achieved_goal"] / self.scale], dim=1))

    DummyVecEnv.step_wait = timed
    n = _num_envs(env_name)
    vec = DummyVecEnv([task.make_env for _ in range(n)])
    pixels = task.network == "nature-cnn"
    model = A2C("MultiInputPolicy", vec, n_steps=20, gamma=0.95, ent_coef=0.10, learning_rate=2.5e-4 if pixels else 7e-4,
                policy_kwargs={"features_extractor_class": PixelTorso if pixels else MazeTorso, "net_arch": []},
                seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=20 * n)  # warm-up, as for ours
    env_time[0] = 0.0
    start = time.perf_counter()
    model.learn(total_timesteps=steps, reset_num_timesteps=False)
    wall = time.perf_counter() - start
    del gymnasium
    return {"steps": steps, "wall_s": wall, "env_s": env_time[0], "peak_rss_mib": peak_rss_mib()}


def run_one(name: str, steps: int, env: str = "empty-room") -> dict:
    import torch

    torch.set_num_threads(1)
    if name == "env-single":
        return bench_env_single(steps, env)
    if name == "env-vector":
        return bench_env_vector(steps, env)
    if name == "sb3-a2c":
        return bench_sb3_a2c(steps, env)
    if name in SUBPROCESS_RUNS:
        return bench_ours(name[len("ours-"):-len("-subprocess")], steps, env=env, vector_env="subprocess")
    return bench_ours(name[len("ours-"):], steps, env=env)


# --- the table --------------------------------------------------------------------------------


LABELS = {
    "env-single": "env (single)", "env-vector": "env (4, vector)", "ours-a2c": "ours A2C-equivalent",
    "ours-acer": "ours ACER", "ours-bonus": "ours bonus (ACER + RND bonus)", "ours-novelty-pursuit":
    "ours novelty-pursuit", "sb3-a2c": "SB3 A2C",
    "ours-acer-subprocess": "ours ACER, envs in worker processes",
    "ours-novelty-pursuit-subprocess": "ours novelty-pursuit, envs in worker processes",
    "grid2-acer": "two ACER runs at once (total)", "grid2-bonus": "two bonus runs at once (total)",
    "grid2-novelty-pursuit": "two novelty-pursuit runs at once (total)",
}


def _label(name: str, env: str) -> str:
    return LABELS[name].replace("(4, vector)", f"({_num_envs(env)}, vector)")


def format_table(results: dict[str, dict], steps: int, env: str = "empty-room") -> str:
    lines = [
        f"{env}:",
        "| run | steps/s | wall s | env share | compute floor s | wall / floor | wall / (env + floor) | peak RSS MiB "
        "| replays once full MiB |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in results.items():
        sps = r["steps"] / r["wall_s"]
        floor = r.get("floor_s")
        label = _label(name, env)
        lines.append(
            f"| {label} | {sps:,.0f} | {r['wall_s']:.1f} | {r['env_s'] / r['wall_s']:.0%} | "
            + (f"{floor:.1f} | {r['wall_s'] / floor:.2f}x | {r['wall_s'] / (floor + r['env_s']):.2f}x" if floor
               else "– | – | –")
            + (f" | {r['peak_rss_mib']:.0f}" if "peak_rss_mib" in r else " | –")
            + (f" | {r['replay_capacity_mib']:.0f} |" if "replay_capacity_mib" in r else " | – |")
        )
    if "ours-a2c" in results and "sb3-a2c" in results:
        ours = results["ours-a2c"]["steps"] / results["ours-a2c"]["wall_s"]
        sb3 = results["sb3-a2c"]["steps"] / results["sb3-a2c"]["wall_s"]
        lines.append(f"\nours A2C-equivalent / SB3 A2C: {ours / sb3:.2f}x steps/s")
    for name in ("ours-a2c", "ours-acer", "ours-novelty-pursuit"):
        if name in results:
            parts = ", ".join(f"{k} {v:.1f} s" for k, v in sorted(results[name]["floor_parts"].items()))
            lines.append(f"{LABELS[name]} floor: {parts}")
    for name, r in results.items():
        if r.get("update_ms"):  # one ACER update, as the run made them, at each precision
            times = r["update_ms"]
            ratio = f" (bf16 / fp32 {times['bf16'] / times['fp32']:.2f})" if {"bf16", "fp32"} <= set(times) else ""
            lines.append(f"{_label(name, env)}: ACER update " + ", ".join(f"{k} {v:.1f} ms" for k, v in times.items())
                         + ratio + f"; the run's own precision {r['precision']}")
    lines.append(f"\n{steps} steps per run; {platform.processor() or platform.machine()}, "
                 f"{os.cpu_count()} cores, Python {platform.python_version()}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=20_000, help="environment steps per run (default 20000)")
    parser.add_argument("--runs", default=",".join(RUNS),
                        help="comma-separated runs of " + ", ".join(RUNS + SUBPROCESS_RUNS + GRID_RUNS) + " (default: "
                             "the first " + str(len(RUNS)) + ")")
    parser.add_argument("--out", default=None, help="folder for throughput.json and throughput.md")
    parser.add_argument("--env", default="empty-room", help="env of every row (default empty-room; mario-1-1, ...)")
    parser.add_argument("--one", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(run_one(args.one, args.steps, args.env)))
        return
    results = {}
    for name in args.runs.split(","):
        if name not in RUNS + SUBPROCESS_RUNS + GRID_RUNS:
            parser.error(f"unknown run {name!r}; known: {', '.join(RUNS + SUBPROCESS_RUNS + GRID_RUNS)}")
        one = f"ours-{name[len('grid2-'):]}" if name in GRID_RUNS else name
        command = [sys.executable, __file__, "--one", one, "--steps", str(args.steps), "--env", args.env]
        procs = [subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for _ in range(2 if name in GRID_RUNS else 1)]
        outputs = [proc.communicate() for proc in procs]
        if any(proc.returncode != 0 for proc in procs):
            sys.exit(f"throughput: {name} failed:\n{outputs[0][1][-2000:]}")
        runs = [json.loads(out.strip().splitlines()[-1]) for out, _ in outputs]
        results[name] = runs[0] if len(runs) == 1 else {
            "steps": sum(r["steps"] for r in runs), "wall_s": max(r["wall_s"] for r in runs),
            "env_s": sum(r["env_s"] for r in runs) / 2, "peak_rss_mib": sum(r["peak_rss_mib"] for r in runs)}
        print(f"{_label(name, args.env)}: {results[name]['steps'] / results[name]['wall_s']:,.0f} steps/s",
              file=sys.stderr)
    table = format_table(results, args.steps, args.env)
    print(table)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "throughput.json").write_text(json.dumps(results, indent=2) + "\n")
        (out / "throughput.md").write_text(table + "\n")


if __name__ == "__main__":
    main()
