"""The baselines a researcher would pick instead, each from a maintained library, trained as its
users train it: Stable-Baselines3's PPO and A2C at their defaults, and Tianshou's PPO with the
Intrinsic Curiosity Module (a curiosity-driven peer), on our mazes for the same steps and seeds
as Figure 4, evaluated as we evaluate.

    .venv/bin/pip install -e ".[bench]"        # stable-baselines3, tianshou
    .venv/bin/python benchmarks/peers.py --env four-rooms --seeds 5 --out runs/fig4-four-rooms
    .venv/bin/novelty-pursuit reproduce fig4 --env four-rooms --out runs/fig4-four-rooms

Each run writes ``OUT/runs/LIBRARY-ALGO/seed-S/`` (``sb3-ppo``, ``sb3-a2c``,
``tianshou-ppo-icm``) with ``config.json``, ``metrics.csv`` (the same columns as ``train``:
evaluation rows every ``--eval-interval`` steps, 5 episodes, and a final one of 20),
``summary.json``, ``visits.csv`` (the cells its training steps stood on, as ``explore``
counts them) and the library's saved model; ``reproduce fig4`` draws every such folder it finds
beside the paper's methods, marked as a peer, and lists it in ``figure4_final.csv``, and
``reproduce table1`` puts the entropy of its visits beside the explorers' (copy or run the peer
folders into the table's folder). A finished run (same settings, same version) is reused.

Settings: each library's defaults, except what makes the comparison fair: the Table 3
discount (0.95), 4 parallel envs, the policy an MLP on the flattened observation (image,
one-hot direction, coordinates; SB3's CNN needs images of 36 pixels or more, ours are 7x7).
SB3's PPO and A2C: ``MlpPolicy``. Tianshou 2.0.1's PPO (its ``PPO`` class's defaults, shared
MLP trunk of 64, 64 as its PPO + ICM test) wrapped by ``ICMOnPolicyWrapper`` with the ICM
reference implementation's constants (Pathak et al., 2017, ``noreward-rl``): intrinsic reward
scale eta 0.01 (``PREDICTION_BETA``), forward-loss weight beta 0.2 (``FORWARD_LOSS_WT``), loss
scale 10 (``PREDICTION_LR_SCALE``); its example scripts default the scale to 0, which turns
ICM off. Collection and updates as Tianshou's PPO + ICM test: 2,000 env steps a collection, 10
passes in minibatches of 64, Adam 3e-4. Training is the library's own loop (``learn()``,
``run_training``); the evaluations read the policy's action probabilities and sample from them
with a generator of their own ([seed, 3, step], as ours), so they draw nothing from the
libraries' or torch's global generators and cannot change what is learnt. Every evaluation is
made twice, as ours: sampled from the policy (phase ``eval``) and greedy (``eval-greedy``), on
the same reset seeds; ``reproduce fig4`` shows each policy at its better mode, labelled.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
ALGOS = ("ppo", "a2c", "ppo-icm")
LIBRARY = {"ppo": "sb3", "a2c": "sb3", "ppo-icm": "tianshou"}
# Tianshou's PPO + ICM: the ICM reference implementation's constants and Tianshou's PPO + ICM test's loop
ICM = {"reward_scale": 0.01, "forward_loss_weight": 0.2, "lr_scale": 10.0, "hidden": 64}
# the maze observation's parts in the order a peer's flat input holds them (_policy_view)
PEER_VIEW = ("direction", "image", "achieved_goal")
TIANSHOU_PPO = {"lr": 3e-4, "collection_steps": 2000, "repetitions": 10, "batch_size": 64, "hidden": [64, 64]}


def peer_name(algo: str) -> str:
    return f"{LIBRARY[algo]}-{algo}"


class _Recorder:
    """What a peer's training envs did, read as ``train`` and ``explore`` record it: each
    episode's return and length at the run's step, and the cell of every observation acted on."""

    def __init__(self, shape: tuple[int, int]):
        import numpy as np

        self.visits = np.zeros(shape, np.int64)
        self.episodes: list[tuple[int, float, int]] = []
        self.steps = 0

    def wrap(self, env, frames: bool):
        import gymnasium as gym
        import numpy as np

        recorder = self

        class Record(gym.Wrapper):
            def reset(self, **kwargs):
                obs, info = self.env.reset(**kwargs)
                self.cell, self.total, self.length = obs["achieved_goal"], 0.0, 0
                return obs, info

            def step(self, action):
                x, y = (int(v) for v in np.asarray(self.cell))
                recorder.visits[y, x] += 1
                recorder.steps += 1
                obs, reward, terminated, truncated, info = self.env.step(action)
                self.cell, self.total, self.length = obs["achieved_goal"], self.total + float(reward), self.length + 1
                if terminated or truncated:
                    recorder.episodes.append((recorder.steps, self.total, self.length))
                return obs, reward, terminated, truncated, info

        return _policy_view(Record(env), frames)


def _policy_view(env, frames: bool):
    """What a peer's policy reads: a maze's observation flattened as gymnasium's
    ``FlattenObservation`` flattens it, in the order the peers have always read it (one-hot
    direction, image, coordinates: the sorted order of the keys before the achieved goal was
    named ``achieved_goal``, so that the peers' networks and numbers stay as they were); with
    ``frames`` (the task's frame stack, SuperMarioBros) the frames alone, channels first, as
    vanilla reads them (Section 5: raw image inputs)."""
    from collections import OrderedDict

    import gymnasium as gym
    import numpy as np

    if not frames:
        space = gym.spaces.Dict(OrderedDict((k, env.observation_space[k]) for k in PEER_VIEW))
        return gym.wrappers.TransformObservation(env, lambda obs: gym.spaces.flatten(space, obs),
                                                 gym.spaces.flatten_space(space))
    shape = env.observation_space["image"].shape
    frames = gym.spaces.Box(0, 255, (shape[2], shape[0], shape[1]), np.uint8)
    return gym.wrappers.TransformObservation(env, lambda obs: np.ascontiguousarray(obs["image"].transpose(2, 0, 1)),
                                             frames)


def _frame_networks():
    """The networks Tianshou asks for on frames (ours; the algorithm stays Tianshou's): the
    policy's trunk, Mnih et al.'s CNN (A.4's network on SuperMarioBros), shared by actor and
    critic; ICM's feature encoder, Pathak et al.'s four 3x3 convolutions of 32, stride 2, ELU."""
    import torch
    from torch import nn
    from tianshou.utils.net.common import ModuleWithVectorOutput

    class NatureTrunk(ModuleWithVectorOutput):
        def __init__(self):
            super().__init__(512)
            self.net = nn.Sequential(nn.Conv2d(4, 32, 8, 4), nn.ReLU(), nn.Conv2d(32, 64, 4, 2), nn.ReLU(),
                                     nn.Conv2d(64, 64, 3, 1), nn.ReLU(), nn.Flatten(), nn.Linear(3136, 512), nn.ReLU())

        def forward(self, obs, state=None, info=None):
            return self.net(torch.as_tensor(obs, dtype=torch.float32, device=self.net[0].weight.device) / 255.0), state

    class ICMEncoder(nn.Module):
        def __init__(self):
            super().__init__()
            layers = []
            for channels in (4, 32, 32, 32):
                layers += [nn.Conv2d(channels, 32, 3, stride=2, padding=1), nn.ELU()]
            self.net = nn.Sequential(*layers, nn.Flatten())

        def forward(self, obs):
            return self.net(obs / 255.0)

    return NatureTrunk(), ICMEncoder(), 32 * 6 * 6


def _train_sb3(algo: str, make, seed: int, steps: int, on_step, recorder):
    """SB3's PPO or A2C at its defaults, ``learn()``; ``on_step(num_timesteps, probs,
    episodes)`` after each vector step, ``probs(obs)`` the policy's action probabilities,
    ``episodes`` those that ended (step, return, length; SB3's Monitor's). Returns the steps
    taken (whole rollouts: PPO's last may pass ``steps``) and a function that saves the model."""
    import torch
    from stable_baselines3 import A2C, PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    envs = make_vec_env(make, n_envs=4, seed=seed)
    policy = "CnnPolicy" if len(envs.observation_space.shape) == 3 else "MlpPolicy"  # frames, or a maze's vector
    model = (PPO if algo == "ppo" else A2C)(policy, envs, gamma=0.95, seed=seed, verbose=0, device="cpu")

    def probs(obs):
        with torch.no_grad():
            tensor, _ = model.policy.obs_to_tensor(obs)
            return model.policy.get_distribution(tensor).distribution.probs.numpy()

    class Hook(BaseCallback):
        def _on_step(self) -> bool:
            on_step(self.num_timesteps, probs, [(self.num_timesteps, info["episode"]["r"], info["episode"]["l"])
                                                for info in self.locals.get("infos", []) if "episode" in info])
            return True

    model.learn(total_timesteps=steps, callback=Hook())
    return int(model.num_timesteps), lambda out: model.save(out / "model.zip")  # SB3's PPO.load / A2C.load


def _train_tianshou_icm(algo: str, make, seed: int, steps: int, on_step, recorder):
    """Tianshou's PPO with its Intrinsic Curiosity Module (module docstring), ``run_training``;
    ``on_step`` before each collection and after the last, the episodes as ``recorder`` saw
    them. As ``_train_sb3``."""
    import numpy as np
    import torch
    from tianshou.algorithm import PPO
    from tianshou.algorithm.modelbased.icm import ICMOnPolicyWrapper
    from tianshou.algorithm.modelfree.reinforce import DiscreteActorPolicy
    from tianshou.algorithm.optim import AdamOptimizerFactory
    from tianshou.data import Collector, VectorReplayBuffer
    from tianshou.env import DummyVectorEnv
    from tianshou.trainer import OnPolicyTrainerParams
    from tianshou.utils.net.common import MLP, Net
    from tianshou.utils.net.discrete import DiscreteActor, DiscreteCritic, IntrinsicCuriosityModule

    np.random.seed(seed)
    torch.manual_seed(seed)
    envs = DummyVectorEnv([make for _ in range(4)])
    envs.seed(seed)
    probe = make()
    obs_dim, n_actions = int(np.prod(probe.observation_space.shape)), int(probe.action_space.n)
    p = TIANSHOU_PPO
    frames = len(probe.observation_space.shape) == 3
    if frames:
        trunk, features, feature_dim = _frame_networks()
    else:
        trunk = Net(state_shape=obs_dim, hidden_sizes=p["hidden"])
        features, feature_dim = MLP(input_dim=obs_dim, output_dim=ICM["hidden"], hidden_sizes=[ICM["hidden"]]), \
            ICM["hidden"]
    actor = DiscreteActor(preprocess_net=trunk, action_shape=n_actions, softmax_output=False)
    critic = DiscreteCritic(preprocess_net=trunk)
    policy = DiscreteActorPolicy(actor=actor, action_space=probe.action_space)
    ppo = PPO(policy=policy, critic=critic, optim=AdamOptimizerFactory(lr=p["lr"]), gamma=0.95)
    icm = IntrinsicCuriosityModule(feature_net=features, feature_dim=feature_dim, action_dim=n_actions,
                                   hidden_sizes=[ICM["hidden"]])
    algorithm = ICMOnPolicyWrapper(wrapped_algorithm=ppo, model=icm, optim=AdamOptimizerFactory(lr=p["lr"]),
                                   lr_scale=ICM["lr_scale"], reward_scale=ICM["reward_scale"],
                                   forward_loss_weight=ICM["forward_loss_weight"])
    collector = Collector(algorithm, envs, VectorReplayBuffer(10 * p["collection_steps"], len(envs)))

    def probs(obs):
        with torch.no_grad():
            logits, _ = actor(torch.as_tensor(obs, dtype=torch.float32)[None])
            return torch.softmax(logits, -1).numpy()

    logged = [0]

    def report(step: int, evaluating: bool = True) -> None:
        on_step(step, probs, recorder.episodes[logged[0]:], evaluating)
        logged[0] = len(recorder.episodes)

    epoch = 10_000 if steps % 10_000 == 0 else p["collection_steps"]
    algorithm.run_training(OnPolicyTrainerParams(
        training_collector=collector, max_epochs=max(1, steps // epoch), epoch_num_steps=epoch,
        collection_step_num_env_steps=p["collection_steps"], update_step_num_repetitions=p["repetitions"],
        batch_size=p["batch_size"], training_fn=lambda _epoch, env_step: report(env_step), verbose=False,
        show_progress=False))
    report(recorder.steps, evaluating=False)  # the last episodes; the final evaluation follows
    return recorder.steps, lambda out: torch.save(algorithm.state_dict(), out / "model.pt")  # load_state_dict


def run_one(algo: str, env_name: str, seed: int, steps: int, eval_interval: int, run_dir: str) -> dict:
    import numpy as np
    import torch

    from novelty_pursuit.run.collect import sample_categorical
    from novelty_pursuit.envs import make_env, resolve_task
    from novelty_pursuit.run.measure import bootstrap_interval, max_entropy, visit_entropy, write_visits_csv
    from novelty_pursuit.run.run_dir import RECORD, MetricsWriter, write_json, write_record
    from novelty_pursuit.version import __version__

    torch.set_num_threads(1)
    out = Path(run_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / RECORD).unlink(missing_ok=True)  # a run again is unfinished until its new record
    method = peer_name(algo)
    task = resolve_task(env_name)
    frames = task.frame_stack
    if LIBRARY[algo] == "sb3":
        settings = {"policy": "CnnPolicy on the frames" if frames else "MlpPolicy on FlattenObservation"}
    else:
        settings = {"policy": "Nature CNN on the frames" if frames else "MLP on FlattenObservation",
                    "ppo": TIANSHOU_PPO, "icm": ICM}
    config = {"method": method, "env": env_name, "seed": seed, "steps": steps, "eval_interval": eval_interval,
              "peer": True, "library": LIBRARY[algo], "gamma": 0.95, "num_envs": 4, **settings,
              "version": __version__}
    write_json(out / "config.json", config)
    reachable = task.reachable()
    recorder = _Recorder(reachable.shape)
    make = lambda: recorder.wrap(make_env(env_name), frames)  # noqa: E731
    eval_env = _policy_view(make_env(env_name), frames)  # not recorded: evaluations are no training
    writer = MetricsWriter(out)

    def play(step: int, episodes: int, greedy: bool) -> tuple[list[float], list[int], list[bool]]:
        rng = np.random.default_rng([seed, 3, step])
        returns, lengths, successes = [], [], []
        for k in range(episodes):
            obs, _ = eval_env.reset(seed=seed * 1000 + k)
            total, length, done = 0.0, 0, False
            while not done:
                p = current["probs"](obs)
                action = int(p.argmax()) if greedy else int(sample_categorical(p, rng)[0])
                obs, reward, terminated, truncated, info = eval_env.step(action)
                total, length, done = total + float(reward), length + 1, terminated or truncated
            returns.append(total)
            lengths.append(length)
            # SuperMarioBros' flag; on a maze a positive return, as the peers' numbers have read it since 0.3.0
            successes.append(task.succeeded(reward, terminated, info) if task.success_key else total > 0)
        return returns, lengths, successes

    def evaluate(step: int, episodes: int) -> dict[str, tuple[list[float], list[bool]]]:
        sampled, greedy = play(step, episodes, False), play(step, episodes, True)
        writer.evaluation(step, *sampled[:2], method)
        writer.evaluation(step, *greedy[:2], method, "eval-greedy")
        reached.append(any(sampled[2]))
        return {"sampled": (sampled[0], sampled[2]), "greedy": (greedy[0], greedy[2])}

    next_eval, current, reached = [0], {}, []

    def on_step(step: int, probs, episodes, evaluating: bool = True) -> None:
        current["probs"] = probs
        for episode in episodes:
            writer.episode(*episode, method)
        if evaluating and step >= next_eval[0]:
            evaluate(step, 5)
            next_eval[0] += eval_interval

    start = time.perf_counter()
    train = _train_sb3 if LIBRARY[algo] == "sb3" else _train_tianshou_icm
    taken, save = train(algo, make, seed, steps, on_step, recorder)
    by_mode = evaluate(taken, 20)
    final, final_successes = by_mode["sampled"]
    writer.close()
    save(out)
    write_visits_csv(out / "visits.csv", recorder.visits, reachable)
    low, high = bootstrap_interval(final)
    summary = {"method": method, "seed": seed, "steps": taken,
               "final_return": float(np.mean(final)), "final_return_ci": [low, high], "final_episodes": len(final),
               "final_success_rate": float(np.mean(final_successes)),
               **{f"final_{what}_{mode}": float(np.mean(values[0] if what == "return" else values[1]))
                  for mode, values in by_mode.items() for what in ("return", "success_rate")},
               "ever_succeeded": any(reached),  # in a sampled evaluation, as ours
               "entropy": visit_entropy(recorder.visits), "max_entropy": max_entropy(int(reachable.sum())),
               "visited_cells": int((recorder.visits > 0).sum()), "reachable_cells": int(reachable.sum()),
               "wall_time_s": round(time.perf_counter() - start, 1), "peer": True}
    write_json(out / "summary.json", summary)
    write_record(out)  # last: the run is finished once its record holds, as every run of ours
    return summary


def finished(run_dir: Path, wanted: dict) -> bool:
    """A finished run of these settings (its completion record holds), written since the peers'
    numbers last changed."""
    from novelty_pursuit.run.run_dir import is_complete
    from novelty_pursuit.version import numbers_current

    if not is_complete(run_dir):
        return False
    try:
        saved = json.loads((run_dir / "config.json").read_text())
        json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    return numbers_current("peers", saved.get("version")) and all(saved.get(k) == v for k, v in wanted.items())


def main() -> int:
    from novelty_pursuit.envs import resolve_task
    from novelty_pursuit.errors import NoveltyPursuitError

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="empty-room")
    parser.add_argument("--algos", default="ppo,a2c", help="comma-separated: ppo, a2c (SB3), ppo-icm (Tianshou)")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=None, help="default: Table 3's on a maze, as reproduce fig4; "
                                                                 "60000 on SuperMarioBros, as reproduce table2")
    parser.add_argument("--eval-interval", type=int, default=10_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True, help="the reproduce fig4 output folder to add the peers to")
    parser.add_argument("--force", action="store_true", help="write into a folder that holds other files")
    args = parser.parse_args()
    try:
        if resolve_task(args.env).layout is None and not args.env.startswith("mario-"):
            raise NoveltyPursuitError(f"{args.env}: the peers run on a maze or a SuperMarioBros level")
        algos = [a for a in args.algos.split(",") if a]
        if any(a not in ALGOS for a in algos) or args.seeds <= 0 or args.workers <= 0:
            raise NoveltyPursuitError(f"algos must be among {', '.join(ALGOS)}; seeds and workers positive")
        from novelty_pursuit.grids.grid import make_folder, prepare
        from novelty_pursuit.run.run_dir import RunLock

        make_folder(Path(args.out))
        with RunLock(Path(args.out)):  # one writer per folder, as reproduce's grids
            prepare(Path(args.out), args.force)  # a reproduction folder, as reproduce fig4 expects
            _run_peers(args, algos)
    except NoveltyPursuitError as exc:
        print(f"peers: error: {exc}", file=sys.stderr)
        return 2
    print(f"peers in {args.out}/runs/{{sb3,tianshou}}-*; draw them with: novelty-pursuit reproduce fig4 --env {args.env} "
          f"--out {args.out}")
    return 0


def _run_peers(args: argparse.Namespace, algos: list[str]) -> None:
    """Train each (algo, seed) not finished in ``--out`` (its lock held)."""
    from novelty_pursuit.registry import default_steps
    from novelty_pursuit.grids.table2 import TABLE2_STEPS

    # Table 3's budget on a maze, as reproduce fig4; on SuperMarioBros reproduce table2's on this machine
    steps = args.steps or (TABLE2_STEPS if args.env.startswith("mario-") else default_steps(args.env))
    todo = []
    for algo in algos:
        for seed in range(args.seeds):
            run_dir = Path(args.out) / "runs" / peer_name(algo) / f"seed-{seed}"
            wanted = {"env": args.env, "seed": seed, "steps": steps, "eval_interval": args.eval_interval}
            if not finished(run_dir, wanted):
                todo.append((algo, args.env, seed, steps, args.eval_interval, str(run_dir)))
    with ProcessPoolExecutor(args.workers) as pool:
        for summary in pool.map(run_one, *zip(*todo)) if todo else []:
            print(f"{summary['method']} seed {summary['seed']}: final return {summary['final_return']:+.3f} "
                  f"(95% CI {summary['final_return_ci'][0]:+.3f} to {summary['final_return_ci'][1]:+.3f}) "
                  f"in {summary['wall_time_s']} s", flush=True)


if __name__ == "__main__":
    sys.exit(main())
