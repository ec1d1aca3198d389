"""SegmentationStream: the online learning loop of Algorithm 6 (§4.3.3) as a Gymnasium environment.

### Description
A scenario streams driving frames (each a CRF problem: superpixels, unaries, laser constraint groups and
self-supervised reference labels). For each new frame w the env serves the frames of its window — the
last B frames w−B+1..w (fewer at the very start), shuffled with the env's seed — one per step. Each step
the learner sees the loss and its gradient ∇Θ on the frame being served and answers with ΔΘ; the env
applies Θ ← Θ + ΔΘ. When the window is done the env segments frame w+1 with the current Θ with the CQP
(prequential evaluation: test, then train) and reports its metrics in `info`. Frame 0 is segmented with
the initial Θ at `reset`.

### Action space
`Box(-max_delta, max_delta, (21,), float64)`: ΔΘ in the order unary[0..6], on_diag[0..6], off_diag[0..6].
A finite action outside the box is clipped to it (`info["action_clipped"]`); a non-finite one raises
ValueError. Θ is kept within ±theta_limit by clipping (`info["theta_clipped"]`).

### Observation space (`Dict`)
| key | space | meaning |
|---|---|---|
| `theta` | Box(±theta_limit, (21,)) | Θ before this step's update |
| `grad` | Box((21,)) | ∇Θ of the loss on the frame served (zeros on the terminal observation) |
| `loss` | Box((1,)) | the loss on the frame served |
| `window_pos` | Discrete(B) | position of this step in its window |
| `window_end` | Discrete(2) | 1 on the last step of a window (window-level decisions, e.g. ADAGRAD resets) |
| `switch` | Discrete(2) | 1 on the first step of the window whose new frame w starts a new scenario segment |
| `after_switch` | Discrete(2) | 1 once the window's new frame w is at or past the first switch |
| `reference_share` | Box([0,1], (1,)) | share of the served frame's superpixels with an agree reference label |
| `reference_counts` | Box((7,)) | agree reference labels per class on the served frame |
| `unary_confidence` | Box([0,1], (1,)) | mean over superpixels of the largest normalised unary |

Box entries are at least 1-d (scalars have shape (1,)), as RL libraries and `FlattenObservation` expect.

### Loss
The self-supervised loss of Eq. 4.6–4.10 (`cqp_env.crf.loss`) with the weights the `loss` option names
(`cqp_env.crf.loss_file`: `thesis` by default, Table 4.1 with one regulariser per window), `loss_weights`
overriding single fields. A step carries the regulariser's share `reg_share` says: `window` 1/b of it in
a window of b steps (b = min(B, w + 1)), `seen` 1/(w + 1), `step` all of it. `env.loss.record()` is what
results record of it.

### Rewards
Minus the loss on the served frame after the update (one extra forward solve per step); with
`reward="before"`, minus the loss the observation reported (before the update, no extra solve).

### Starting state
Θ = all ones (Algorithm 6); `reset(seed=...)` makes the trajectory deterministic for a given learner.

### Episode end
Terminated after the window of the second-to-last frame, when the last frame has been segmented; never
truncated. An episode with N frames takes Σ_{w<N−1} min(B, w+1) steps.

Divergence: when the loss or its gradient is not finite (Θ, or the solver, has diverged), the env raises
FloatingPointError by default (`on_divergence="raise"`). With `on_divergence="end"` the step instead ends the
episode (terminated), with reward −`divergence_penalty` (default 1000, larger than any loss of a sane Θ on
the shipped scenarios), `info["diverged"] = True`, and the last finite observation with a zero gradient — as
DACBench's SGD benchmark ends an episode, so an RL agent that drives Θ there learns not to.

### Info
Every step: `frame` (stream index served), `segment`, `window_frame` (w), `action_clipped`,
`theta_clipped`. After a window (and at reset, for frame 0): `segmented` = True, `eval_frame`,
`eval_segment`, `eval_switch`, `eval_after_switch`, `frames_since_switch` (−1 before any switch), and — on
frames with ground truth, every `eval_every`-th frame — `accuracy`, `macro_f1` and `metrics` (per-class
precision/recall/accuracy/F1 and macro averages, cqp_env.core.metrics; undefined ratios are left out).
With `record_timing=True` also the wall-clock seconds `grad_time`, `reward_time` (every step) and
`segment_time` (after a window). They are off by default because they differ from run to run, and
gymnasium's `check_env` requires two runs with the same seed and actions to give equal infos.

### Arguments
`gymnasium.make("cqp_env/SegmentationStream-v0", scenario=PATH_OR_MAPPING, B=..., gradient="autodiff"|"fd",
iterations=..., pairwise="constant"|"contrast", loss="thesis"|"thesis-per-step"|"tuned"|PATH,
loss_weights={...}, eval_every=...,
max_delta=..., theta_limit=..., reward="after"|"before", on_divergence="raise"|"end", divergence_penalty=1000,
cache_dir=..., record_timing=False, references="thesis")`; unset options come from the scenario's `env:` block.

`references` names the reference rule of the frames' S_agree/S_differ (`thesis`, Eq. 4.6/4.7, the default;
`laser`, `laser-plda`: ground, vegetation, building and sky from the laser's geometry,
cqp_env.perception.references), optionally with `+guard`: an agree set is dropped while the laser's geometry
contradicts it over recent frames (cqp_env.online.reference_guard; `info["references_dropped"]` names the
sets dropped for the window). A run's key records it when it is not `thesis` (docs/oracle.md "Laser references").
A learner that needs the frame itself reads `env.unwrapped.current_problem` (the FrameProblem served,
with its superpixel map, groups and reference labels), `env.unwrapped.current_frame` (its image and scan,
loaded on access; None for random problems) and `env.unwrapped.current_scenario_frame` (segment, flags).
"""
from __future__ import annotations

import copy
import dataclasses
import time
from collections import deque

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from learners import did_you_mean
from cqp_env.core.classes import N_CLASSES, N_THETA, initial_theta
from cqp_env.crf import loss, loss_and_grad, solve_relaxed
from cqp_env.crf.loss_file import resolve_loss
from cqp_env.core.metrics import frame_metrics
from cqp_env.scenarios import EnvOptionError, EnvOptions, load_scenario
from cqp_env.online.reference_guard import ReferenceGuard
from cqp_env.online.scenario_frames import ScenarioFrames
from cqp_env.perception.references import REFERENCE_RULES

BIG = float(np.finfo(np.float32).max)


class Diverged(FloatingPointError):
    """The loss or its gradient is not finite: Θ or the solver has diverged."""


class SegmentationStream(gym.Env):
    """Online learning of the CQP's Θ over a scenario's frame stream (Algorithm 6); see the module docstring."""

    metadata = {"render_modes": []}

    def __init__(self, scenario, cache_dir=None, record_timing=False, references="thesis", **options):
        self.scenario = load_scenario(scenario)
        self.record_timing = bool(record_timing)
        self.references = references
        self.reference_rule, self.guarded = reference_option(references)
        self.guard = None  # the episode's ReferenceGuard under `+guard` (made by reset)
        self.options = _options(self.scenario.env, options)
        self.cache_dir = cache_dir

        o = self.options
        if self.scenario.loss is not None and (o.loss, o.loss_weights) == (self.scenario.env.loss,
                                                                           self.scenario.env.loss_weights):
            self._use_loss(self.scenario.loss)  # the loss the scenario's reading resolved (its file read then)
        else:
            self.set_loss(o.loss, o.loss_weights)  # validated now, not at the first step
        o = self.options
        self.action_space = spaces.Box(-o.max_delta, o.max_delta, (N_THETA,), np.float64)
        self.observation_space = spaces.Dict({
            "theta": spaces.Box(-o.theta_limit, o.theta_limit, (N_THETA,), np.float64),
            "grad": spaces.Box(-BIG, BIG, (N_THETA,), np.float64),
            "loss": spaces.Box(-BIG, BIG, (1,), np.float64),
            "window_pos": spaces.Discrete(o.B),
            "window_end": spaces.Discrete(2),
            "switch": spaces.Discrete(2),
            "after_switch": spaces.Discrete(2),
            "reference_share": spaces.Box(0.0, 1.0, (1,), np.float64),
            "reference_counts": spaces.Box(0.0, BIG, (N_CLASSES,), np.float64),
            "unary_confidence": spaces.Box(0.0, 1.0, (1,), np.float64),
        })
        if self.scenario.frames < 2:
            raise ValueError(f"scenario {self.scenario.name!r} has {self.scenario.frames} frame; at least 2 are needed")
        self.scenario_frames = None  # the ScenarioFrames of the episode (made by reset)
        self.run_seed = 0
        self.current_scenario_frame = None
        self._source_problems = {}  # kept across resets: preparing or opening a source is done once
        # the episode's state, set by reset() and step()
        self.theta = initial_theta()
        self.window = deque(maxlen=o.B)  # ScenarioFrame items of the current window
        self.w = 0                       # the window's new frame
        self.order, self.position = [], 0  # the window's shuffled serving order, the step's place in it
        self._done = False
        self._summaries = {}             # (stream index, sets dropped) -> its frame-only observation entries
        self._grad_time, self._served_loss, self._last_obs_frame = 0.0, float("nan"), None

    @property
    def n_steps(self) -> int:
        """Steps in one episode: Σ_{w < N−1} min(B, w + 1) for a stream of N frames."""
        windows = np.arange(self.scenario.frames - 1)
        return int(np.minimum(self.options.B, windows + 1).sum())

    @property
    def current_frame(self):
        """The Frame (image, Velodyne scan, calibration) being served, or None for random problems.

        Loaded on access: a simulated frame is rendered again, which takes seconds.
        """
        return None if self.current_scenario_frame is None else self.current_scenario_frame.load_frame()

    @property
    def current_problem(self):
        """The FrameProblem of the frame being served (superpixel map, groups, reference labels)."""
        return None if self.current_scenario_frame is None else self.current_scenario_frame.problem

    def set_loss(self, loss: str = "thesis", loss_weights: dict | None = None):
        """Use the loss `loss` names (cqp_env.crf.loss_file; a path from the working folder — a scenario's is already
        absolute) with `loss_weights` field overrides from the next step on; between episodes, it lets a
        search over loss weights reuse one env and its opened frame sources."""
        try:
            choice = resolve_loss(loss, loss_weights)
        except ValueError as error:
            raise ValueError(f"SegmentationStream: loss={loss!r}: {error}") from None
        self._use_loss(choice)

    def _use_loss(self, choice):
        """Run the loss `choice` (a resolved LossChoice) from the next step on."""
        self.loss, self.loss_weights = choice, choice.weights
        self.options = dataclasses.replace(self.options, loss=choice.name, loss_weights=dict(choice.overrides))

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if options:
            raise ValueError(f"reset options are not supported, got {sorted(options)}")
        if seed is not None:  # the run seed also picks the worlds of a scenario with `worlds:` a range
            self.run_seed = int(seed)
        stream_seed = int(self.np_random.integers(2**31 - 1))
        self.scenario_frames = ScenarioFrames(self.scenario, seed=stream_seed, cache_dir=self.cache_dir,
                                     sources=self._source_problems, run_seed=self.run_seed,
                                     references=self.reference_rule)
        self.theta = initial_theta()
        self.window = deque(maxlen=self.options.B)
        self._summaries = {}
        self.guard = ReferenceGuard() if self.guarded else None
        first = self.scenario_frames.frame(0)
        self.window.append(first)
        self._guard(first)
        info = self._segment(first)
        self.w = 0
        self._start_window()
        obs = self._serve()
        info.update(self._step_info(action_clipped=False, theta_clipped=False, reward_time=0.0))
        return obs, self._public(info)

    def step(self, action):
        if self.scenario_frames is None:
            raise RuntimeError("call reset() before step()")
        if self._done:
            raise RuntimeError("the episode has terminated; call reset()")
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (N_THETA,):
            raise ValueError(f"action must be ΔΘ with shape ({N_THETA},), got {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action has non-finite entries at {np.flatnonzero(~np.isfinite(action)).tolist()}")
        clipped = np.clip(action, self.action_space.low, self.action_space.high)
        theta = self.theta + clipped
        bounded = np.clip(theta, -self.options.theta_limit, self.options.theta_limit)
        action_clipped, theta_clipped = bool(np.any(clipped != action)), bool(np.any(bounded != theta))
        self.theta = bounded

        try:
            return self._advance(action_clipped, theta_clipped)
        except Diverged as error:
            if self.options.on_divergence == "raise":
                raise
            self._done = True
            info = self._step_info(action_clipped=action_clipped, theta_clipped=theta_clipped, reward_time=0.0)
            info.update(diverged=True, divergence=str(error))
            obs = self._observation(self._last_obs_frame, self._served_loss, np.zeros(N_THETA))
            return obs, -float(self.options.divergence_penalty), True, False, self._public(info)

    def _advance(self, action_clipped, theta_clipped):
        """The rest of a step once Θ is updated: the reward's loss, segmenting after a window, the next frame."""
        start = time.perf_counter()
        if self.options.reward == "after":
            loss_after = self._loss(self._served(self.current_scenario_frame))
            if not np.isfinite(loss_after) and self.options.on_divergence == "end":
                raise Diverged(f"loss not finite on frame {self.current_scenario_frame.index} at "
                               f"theta={self.theta.tolist()}")
        else:
            loss_after = self._served_loss
        reward_time = time.perf_counter() - start
        self.position += 1
        info = {}
        if self.position == len(self.order):
            frame = self.scenario_frames.frame(self.w + 1)
            info = self._segment(frame)
            self.w += 1
            self._done = self.w == len(self.scenario_frames) - 1
            if not self._done:
                self.window.append(frame)
                self._guard(frame)
                self._start_window()
        if self._done:
            obs = self._observation(self._last_obs_frame, loss_after, np.zeros(N_THETA))
        else:
            obs = self._serve()
        info.update(self._step_info(action_clipped=action_clipped, theta_clipped=theta_clipped,
                                    reward_time=reward_time))
        return obs, -float(loss_after), self._done, False, self._public(info)

    # ------------------------------------------------------------------ Algorithm 6 pieces
    def _start_window(self):
        """Shuffle the window of frame w (the last ≤ B frames) with the env's generator."""
        self.order = list(self.np_random.permutation(len(self.window)))
        self.position = 0
        self._done = False
        kept = {f.index for f in self.window}
        self._summaries = {key: summary for key, summary in self._summaries.items() if key[0] in kept}

    def _guard(self, frame):
        """Under `+guard`: take the window's new frame into the drift statistic, which decides the sets dropped
        from the frames served in its window."""
        if self.guard is not None:
            self.guard.observe_problem(frame.problem)

    def _served(self, frame):
        """The problem the loss sees of a frame: its own, or under `+guard` without the sets dropped now."""
        if self.guard is None or not self.guard.dropped.any():
            return frame.problem
        problem = copy.copy(frame.problem)
        problem.agree = self.guard.apply(problem.agree)
        return problem

    def _serve(self):
        """Loss and gradient on the window's next frame; the observation the learner answers."""
        frame = self.window[self.order[self.position]]
        self.current_scenario_frame = frame

        start = time.perf_counter()
        loss, grad = loss_and_grad([self._served(frame)], self.theta, gradient=self.options.gradient,
                                   weights=self._step_weights(), pairwise=self.options.pairwise,
                                   iterations=self.options.iterations)
        self._grad_time = time.perf_counter() - start
        grad = np.asarray(grad, dtype=np.float64)
        if not (np.isfinite(loss) and np.all(np.isfinite(grad))):
            raise Diverged(f"loss or gradient not finite on frame {frame.index} at theta={self.theta.tolist()}")
        self._last_obs_frame, self._served_loss = frame, float(loss)
        return self._observation(frame, loss, grad)

    def _summary(self, frame) -> dict:
        """The observation entries that depend on the served frame (and the sets the guard drops) alone, computed
        once per frame and dropped sets."""
        key = (frame.index, None if self.guard is None else self.guard.dropped.tobytes())
        summary = self._summaries.get(key)
        if summary is None:
            problem = self._served(frame)
            unary = problem.unary / np.maximum(problem.unary.sum(1, keepdims=True), 1e-12)
            agreed = problem.agree >= 0
            summary = self._summaries[key] = {
                "reference_share": float(agreed.mean()),
                "reference_counts": np.bincount(problem.agree[agreed], minlength=N_CLASSES).astype(np.float64),
                "unary_confidence": float(unary.max(1).mean()),
            }
        return summary

    def _observation(self, frame, loss, grad):
        summary = self._summary(frame)
        window_frame = self.window[-1]
        return {
            "theta": self.theta.copy(),
            "grad": np.asarray(grad, dtype=np.float64).copy(),
            "loss": np.array([float(loss)]),
            "window_pos": np.int64(min(self.position, len(self.order) - 1)),
            "window_end": np.int64(self.position >= len(self.order) - 1),
            "switch": np.int64(window_frame.switch and self.position == 0),
            "after_switch": np.int64(window_frame.after_switch),
            "reference_share": np.array([summary["reference_share"]]),
            "reference_counts": summary["reference_counts"].copy(),
            "unary_confidence": np.array([summary["unary_confidence"]]),
        }

    def _segment(self, frame):
        """Segment a frame with the current Θ (CQP) and score it against its ground truth."""
        info = {"segmented": True, "eval_frame": frame.index, "eval_segment": frame.segment,
                "eval_switch": frame.switch, "eval_after_switch": frame.after_switch,
                "frames_since_switch": frame.frames_since_switch, "segment_time": 0.0}
        if frame.index % self.options.eval_every:
            return info

        start = time.perf_counter()
        solution = solve_relaxed(frame.problem, self.theta, pairwise=self.options.pairwise,
                                 max_iter=self.options.iterations)
        info["segment_time"] = time.perf_counter() - start
        # undefined ratios (NaN: class absent from truth and prediction) are left out
        metrics = {k: v for k, v in frame_metrics(frame.problem, solution.labels, frame.pixel_labels).items()
                   if np.isfinite(v)}
        if "accuracy" in metrics:
            info.update(accuracy=metrics["accuracy"], macro_f1=metrics["macro_f1"], metrics=metrics)
        return info

    def _loss(self, problem) -> float:
        return loss([problem], self.theta, weights=self._step_weights(), pairwise=self.options.pairwise,
                    iterations=self.options.iterations)

    def _step_weights(self):
        """The loss weights of this step: the regulariser's share of a window of its frames (`reg_share`)."""
        return self.loss_weights.step_weights(window=len(self.order), seen=self.w + 1)

    def _public(self, info):
        """The info dict handed out: without wall-clock timings when record_timing is off."""
        if not self.record_timing:
            for key in ("grad_time", "reward_time", "segment_time"):
                info.pop(key, None)
        return info

    def _step_info(self, action_clipped, theta_clipped, reward_time):
        frame = self.current_scenario_frame
        info = {"frame": frame.index, "segment": frame.segment, "window_frame": self.w,
                "grad_time": self._grad_time, "reward_time": reward_time,
                "action_clipped": action_clipped, "theta_clipped": theta_clipped}
        if self.guard is not None:
            info["references_dropped"] = self.guard.dropped_names()
        return info


def reference_option(references) -> tuple[str, bool]:
    """(rule, guarded) of the env's `references` option: a rule of REFERENCE_RULES, optionally with `+guard`."""
    rule, plus, guard = references.partition("+") if isinstance(references, str) else (None, "", "")
    if rule not in REFERENCE_RULES or (plus and guard != "guard"):
        known = ", ".join(f"{r}, {r}+guard" for r in REFERENCE_RULES)
        raise ValueError(f"SegmentationStream: references must be one of {known}; got {references!r}")
    return rule, bool(plus)


def _options(defaults: EnvOptions, given: dict) -> EnvOptions:
    """Scenario env options overridden by keyword arguments, validated with messages naming the option."""
    known = sorted(f.name for f in dataclasses.fields(EnvOptions))
    for key in given:
        if key not in known:
            raise TypeError(f"SegmentationStream: unknown option {key!r}{did_you_mean(key, known)}; "
                            f"accepted: {', '.join(known)}")
    try:
        return dataclasses.replace(defaults, **given)  # EnvOptions checks every value
    except EnvOptionError as error:
        raise ValueError(f"SegmentationStream: {error}") from None
