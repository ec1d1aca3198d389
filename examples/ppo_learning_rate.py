"""Can an RL agent learn when to speed up or slow down ADAGRAD? PPO on `LearningRateControl`.

PPO (stable-baselines3) trains on training worlds of a problem-level switch scenario, with the accuracy
reward (ground truth: allowed in training, never at deployment). Its deterministic policy is then scored on
evaluation worlds it never saw, beside the base learner alone (a = 0: plain ADAGRAD) and a frozen Θ, as
recovery (mean accuracy over the frames after the switch), as mean ± 95 % CI (t) over worlds.

    .venv/bin/python examples/ppo_learning_rate.py --timesteps 20000 --worlds 5 --out results/ppo_example
    .venv/bin/python examples/ppo_learning_rate.py --quick    # about a minute: a smoke run, not a finding
    .venv/bin/python examples/ppo_learning_rate.py --policy results/ppo_example/ppo_policy.zip

Writes OUT/ppo_learning_rate.json (every world's figures, the command, the seeds and the policy's training
settings) and OUT/ppo_learning_rate.png (recovery per world); a trained policy is saved as OUT/ppo_policy.zip.
With --policy nothing is trained: the JSON records the loaded policy's own settings (its file, timesteps
trained, n_steps, batch size, epochs, gamma, seed).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm

import cqp_env  # noqa: F401 - registers the env
import learners
from cqp_env.core.metrics import format_interval, interval_label, student_interval
from cqp_env.runs.runner import run_episode, summarise
from cqp_env.scenarios import derived_mapping, load_scenario
from cqp_env.core.storage import write_text_atomic
from cqp_env.wrappers import LearningRateControl

ENV_ID = "cqp_env/SegmentationStream-v0"


QUICK = {"timesteps": 256, "worlds": 3, "training_worlds": 2, "frames": 8}


def scenario(name: str, worlds: str, frames: int | None = None) -> dict:
    """The shipped scenario `name` with its worlds taken from a range (run seed k → worlds base + 10k + i),
    each segment cut to `frames` frames when given."""
    mapping = derived_mapping(name, worlds=worlds)
    for segment in mapping["segments"] if frames else ():
        segment["frames"] = frames
    return mapping


def policy_settings(model, path) -> dict:
    """What a policy was trained with, read from the policy itself (saved with it by stable-baselines3)."""
    return {"policy": str(path) if path else None, "timesteps_trained": int(model.num_timesteps),
            "n_steps": int(model.n_steps), "batch_size": int(model.batch_size), "n_epochs": int(model.n_epochs),
            "gamma": float(model.gamma), "seed": model.seed}


class ProgressBar(BaseCallback):
    """Advances a tqdm bar by one per environment step of training."""

    def __init__(self, bar):
        super().__init__()
        self.bar = bar

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True


class EpisodeWorlds(gym.Wrapper):
    """Each episode on the next run seed's worlds (0, 1, …, n − 1, 0, …): the agent trains on n worlds, not one."""

    def __init__(self, env, n: int):
        super().__init__(env)
        self.n, self.episode = int(n), 0

    def reset(self, *, seed=None, options=None):
        world, self.episode = self.episode % self.n, self.episode + 1
        return self.env.reset(seed=world, options=options)


def recovery_of_policy(model, mapping, seed: int) -> tuple[float, list]:
    """Recovery of ADAGRAD whose step the trained agent scales, on the worlds of run seed `seed`, and the
    agent's actions (log10 multipliers) step by step."""
    env = LearningRateControl(gym.make(ENV_ID, scenario=mapping), learner="adagrad", reward="accuracy")
    obs, info = env.reset(seed=seed)
    rows, actions, terminated = [], [], False
    while not terminated:
        action, _ = model.predict(obs, deterministic=True)
        actions.append(env.log_multiplier(action[0]))
        obs, _, terminated, _, info = env.step(action)
        if info.get("segmented"):
            rows.append({"frame": info["eval_frame"], "accuracy": info["accuracy"], "learner_resets": 0})
    spec = load_scenario(mapping)
    return summarise(rows, spec.switch_frames(), spec.recovery_frames)["recovery"], actions


def recovery_of_learner(name: str, mapping, seed: int) -> float:
    """Recovery of a plain learner on the worlds of run seed `seed`."""
    env = gym.make(ENV_ID, scenario=mapping).unwrapped
    rows, _ = run_episode(env, learners.make(name), seed)
    spec = load_scenario(mapping)
    return summarise(rows, spec.switch_frames(), spec.recovery_frames)["recovery"]


def plot(figures: dict, path: Path):
    """Recovery per evaluation world, one marker per policy."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for offset, (name, values) in zip((-0.2, 0.0, 0.2), figures.items()):
        ax.plot(np.arange(len(values)) + offset, values, "o", label=name)
    ax.set_xlabel("evaluation world (run seed)")
    ax.set_ylabel("recovery (accuracy after the switch)")
    ax.set_title(f"PPO-scaled ADAGRAD vs ADAGRAD vs frozen Θ ({len(next(iter(figures.values())))} worlds)",
                 fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default="problems_switch_small", help="a shipped problem-level scenario")
    parser.add_argument("--timesteps", type=int, default=20000, help="PPO training steps (default 20000)")
    parser.add_argument("--worlds", type=int, default=5, help="evaluation worlds (run seeds 0..N-1)")
    parser.add_argument("--training-worlds", type=int, default=20, help="training worlds PPO cycles through")
    parser.add_argument("--policy", help="score a policy saved by an earlier run (ppo_policy.zip) instead of training")
    parser.add_argument("--quick", action="store_true",
                        help=f"a smoke run of about a minute: {QUICK['timesteps']} steps, {QUICK['frames']} frames a "
                             f"segment, {QUICK['worlds']} evaluation worlds")
    parser.add_argument("--frames", type=int, help="frames per segment (default: the scenario's)")
    parser.add_argument("--out", default="results/ppo_example", help="folder of the JSON, plot and policy")
    args = parser.parse_args(argv)
    if args.quick:
        for key, value in QUICK.items():
            if key != "frames" and parser.get_default(key) == getattr(args, key):
                setattr(args, key, value)
        args.frames = args.frames or QUICK["frames"]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    written = [out / "ppo_learning_rate.json", out / "ppo_learning_rate.png"]
    if args.policy:
        model = PPO.load(args.policy)
    else:
        training = scenario(args.scenario, "training", args.frames)
        env = EpisodeWorlds(LearningRateControl(gym.make(ENV_ID, scenario=training), learner="adagrad",
                                                reward="accuracy"), args.training_worlds)
        model = PPO("MlpPolicy", env, n_steps=256, batch_size=64, n_epochs=4, gamma=0.98, seed=0, verbose=0)
        with tqdm(total=args.timesteps, desc="PPO training", unit="step") as bar:
            model.learn(total_timesteps=args.timesteps, callback=ProgressBar(bar))
        model.save(out / "ppo_policy")
        written.append(out / "ppo_policy.zip")

    evaluation = scenario(args.scenario, "evaluation", args.frames)
    figures, actions = {"ppo-scaled adagrad": [], "adagrad": [], "frozen": []}, []
    for seed in tqdm(range(args.worlds), desc="evaluation worlds", unit="world"):
        recovery, taken = recovery_of_policy(model, evaluation, seed)
        figures["ppo-scaled adagrad"].append(recovery)
        actions += taken
        figures["adagrad"].append(recovery_of_learner("adagrad", evaluation, seed))
        figures["frozen"].append(recovery_of_learner("frozen", evaluation, seed))
    summary = {name: dict(zip(("mean", "interval"), student_interval(values)), per_world=values)
               for name, values in figures.items()}
    record = {"command": " ".join([Path(sys.argv[0]).name, *(argv or sys.argv[1:])]), "scenario": args.scenario,
              "training": policy_settings(model, args.policy),
              "training_run_seeds": None if args.policy else list(range(args.training_worlds)),
              "frames_per_segment": args.frames, "interval": interval_label(args.worlds) + " worlds",
              "evaluation_run_seeds": list(range(args.worlds)), "recovery": summary,
              "actions": {"mean": float(np.mean(actions)), "quantiles_5_50_95": np.percentile(actions, [5, 50, 95]).tolist()}}
    write_text_atomic(out / "ppo_learning_rate.json", json.dumps(record, indent=1))
    plot(figures, out / "ppo_learning_rate.png")
    print(f"recovery on evaluation worlds (run seeds 0..{args.worlds - 1}), {interval_label(args.worlds)} worlds:")
    for name, entry in summary.items():
        print(f"{name:<20} recovery {format_interval(entry['per_world'])}  per world "
              + " ".join(f"{v:.3f}" for v in entry["per_world"]))
    low, median, high = record["actions"]["quantiles_5_50_95"]
    print(f"the agent's log10 step multiplier: mean {record['actions']['mean']:+.2f}, 5/50/95 % {low:+.2f} "
          f"{median:+.2f} {high:+.2f} (0 = ADAGRAD's own step)")
    print("written: " + ", ".join(map(str, written)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
