"""LearningRateControl: an RL agent sets the learning rate of a base learner on SegmentationStream.

### Description
The control task of DACBench's SGD benchmark on the online learning of Θ (Algorithm 6). Each step the
base learner (ADAGRAD by default) proposes ΔΘ from the env's observation, the agent answers with a
normalised action a ∈ [−1, 1], mapped to a log10 step multiplier ℓ(a), and the env applies
Θ ← Θ + 10**ℓ(a) · ΔΘ. The base learner's own state (e.g.
ADAGRAD's accumulator) is updated from the gradients as usual and never sees a: the agent controls the
step size, not its direction.

### Action space
`Box(-1, 1, (1,), float32)`, the normalised box RL libraries expect (their checkers warn on any other).
The action maps to the log10 multiplier piecewise linearly through 0, with `log_range = (low, high)`,
low < 0 < high (default (−3, 1)):

    ℓ(a) = −low · a  for a ≤ 0,   ℓ(a) = high · a  for a ≥ 0,

so a = −1 is a step 10**low times the base learner's (1/1000 by default), a = 0 the base learner
unchanged and a = 1 a step 10**high times it (×10). `env.log_multiplier(a)` gives ℓ(a). Finite actions
outside the box are clipped to it; non-finite ones raise ValueError.

### Observation space
`Box((9,), float32)`, entries in the order of `OBSERVATION_KEYS`:
| index | key | meaning |
|---|---|---|
| 0 | `loss` | the loss on the frame served |
| 1 | `loss_trend` | loss minus the exponential moving average of the earlier steps' losses (0 at reset) |
| 2 | `grad_norm` | ‖∇Θ‖ on the frame served (0 on the terminal observation) |
| 3 | `window_end` | 1 on the last step of a window |
| 4 | `switch` | 1 on the first step of the window whose new frame starts a new scenario segment |
| 5 | `after_switch` | 1 once the window's new frame is at or past the first switch |
| 6 | `reference_share` | share of the served frame's superpixels with an agree reference label |
| 7 | `unary_confidence` | mean over superpixels of the largest normalised unary |
| 8 | `progress` | steps taken / steps in the episode, in [0, 1] |

Loss, trend and gradient norm are not normalised (an RL library's observation normaliser can do it).

### Rewards
`reward="loss"` (default): the env's reward, minus the loss on the served frame (after the update unless
the env has `reward="before"`). `reward="accuracy"`: on a step that ends a window, the accuracy of the
frame then segmented (`info["accuracy"]`), else 0. This one is for training only: it is computed from
ground truth, which a deployed learner never has.

### Starting state
`reset(seed=...)` resets the env (Θ = all ones) and the base learner; the same seed and actions give
the same trajectory.

### Episode end
As the env's: terminated once the scenario's last frame is segmented, after `env.unwrapped.n_steps`
steps; never truncated.

### Arguments
`LearningRateControl(env, learner="adagrad", log_range=(-3.0, 1.0), reward="loss", trend_decay=0.9)`:
`env` a SegmentationStream (made directly or with `gymnasium.make`), `learner` a spec string for
`learners.make_from_spec` or a `learners.Learner` (copied), `trend_decay` the moving average's decay.
`info` is the env's.

>>> import gymnasium as gym, cqp_env
>>> from cqp_env.wrappers import LearningRateControl
>>> scenario = {"name": "tiny", "segments": [{"name": "a", "problems": {"m": 80}, "frames": 3, "seed": 1}]}
>>> env = LearningRateControl(gym.make("cqp_env/SegmentationStream-v0", scenario=scenario))
>>> obs, info = env.reset(seed=0)
>>> obs.shape
(9,)
>>> obs, reward, terminated, truncated, info = env.step([0.0])  # a = 0: the base learner's own step
>>> env.log_multiplier(-1.0), env.log_multiplier(0.5)
(-3.0, 0.5)
"""
from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
from gymnasium import spaces

import learners
from cqp_env.online.env import BIG

OBSERVATION_KEYS = ("loss", "loss_trend", "grad_norm", "window_end", "switch", "after_switch",
                    "reference_share", "unary_confidence", "progress")
REWARDS = ("loss", "accuracy")
_LOW = np.array([-BIG, -BIG, 0, 0, 0, 0, 0, 0, 0], dtype=np.float32)
_HIGH = np.array([BIG, BIG, BIG, 1, 1, 1, 1, 1, 1], dtype=np.float32)


class LearningRateControl(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """SegmentationStream as a 1-d learning-rate control task for RL agents; see the module docstring."""

    def __init__(self, env, learner="adagrad", log_range=(-3.0, 1.0), reward="loss", trend_decay=0.9):
        gym.utils.RecordConstructorArgs.__init__(self, learner=learner, log_range=log_range, reward=reward,
                                                 trend_decay=trend_decay)  # lets env.spec remake the wrapper
        super().__init__(env)
        self.log_range = _log_range(log_range)
        if reward not in REWARDS:
            raise ValueError(f"LearningRateControl: reward must be one of {REWARDS}, got {reward!r}")
        if not 0.0 <= trend_decay < 1.0:
            raise ValueError(f"LearningRateControl: trend_decay must lie in [0, 1), got {trend_decay!r}")
        self.learner = learners.make_from_spec(learner) if isinstance(learner, str) else copy.deepcopy(learner)
        self.reward = reward
        self.trend_decay = float(trend_decay)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = spaces.Box(_LOW, _HIGH, dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.learner.reset(obs["theta"])
        self._loss_average, self._steps = None, 0
        return self._observe(obs), info

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (1,) or not np.isfinite(a[0]):
            raise ValueError(f"LearningRateControl: action must be one finite log10 multiplier, got {action!r}")
        delta = 10.0 ** self.log_multiplier(a[0]) * self.learner.step(self._obs)
        obs, reward, terminated, truncated, info = self.env.step(delta)
        self._steps += 1
        if self.reward == "accuracy":
            reward = info.get("accuracy", 0.0)
        return self._observe(obs), float(reward), terminated, truncated, info

    def log_multiplier(self, action) -> float:
        """ℓ(a): the log10 step multiplier of a normalised action (clipped to [−1, 1]); see the module docstring."""
        a = float(np.clip(action, -1.0, 1.0))
        low, high = self.log_range
        return -low * a if a <= 0 else high * a

    def _observe(self, obs) -> np.ndarray:
        """The compact observation vector of the env's observation; updates the loss average."""
        self._obs = obs
        loss = float(obs["loss"][0])
        average = self._loss_average
        self._loss_average = loss if average is None else self.trend_decay * average + (1 - self.trend_decay) * loss
        return np.array([loss, 0.0 if average is None else loss - average, np.linalg.norm(obs["grad"]),
                         obs["window_end"], obs["switch"], obs["after_switch"], obs["reference_share"][0],
                         obs["unary_confidence"][0], self._steps / self.env.unwrapped.n_steps], dtype=np.float32)


def _log_range(log_range) -> tuple[float, float]:
    """(low, high) of the action box, validated: two finite numbers, low < high."""
    try:
        low, high = (float(v) for v in log_range)
    except (TypeError, ValueError):
        low = high = float("nan")
    if not (np.isfinite(low) and np.isfinite(high) and low < 0 < high):
        raise ValueError(f"LearningRateControl: log_range must be two finite numbers low < 0 < high, got {log_range!r}")
    return low, high
