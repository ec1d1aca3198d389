"""Learning through the env on planted problem-level switches: adaptation, the reset rule, drift resets."""
import functools

import numpy as np

import learners
from cqp_env.online.env import SegmentationStream

BEFORE = 15  # frames before the switch


def switch_scenario(bias, after, loss="thesis"):
    return {"name": "planted",
            "segments": [{"name": "before", "problems": {"m": 300}, "frames": BEFORE, "seed": 1},
                         {"name": "after", "problems": {"m": 300, "bias": bias}, "frames": after, "seed": 2}],
            "env": {"B": 5, "loss": loss}}


def episode(spec, scenario, seed=0):
    """Per-frame accuracy, the learner, and the window_end flag of every step (1-based step numbers)."""
    env = SegmentationStream(scenario, record_timing=False)
    obs, info = env.reset(seed=seed)
    learner = learners.make_from_spec(spec)
    learner.reset(obs["theta"])
    accuracy, window_end, switch_step = {0: info["accuracy"]}, {}, None
    step = 0
    while True:
        step += 1
        window_end[step] = bool(obs["window_end"])
        if obs["switch"]:
            switch_step = step
        obs, _, terminated, _, info = env.step(learner.step(obs))
        if info.get("segmented"):
            accuracy[info["eval_frame"]] = info["accuracy"]
        if terminated:
            return np.array([accuracy[i] for i in sorted(accuracy)]), learner, window_end, switch_step


@functools.lru_cache(maxsize=None)
def bias_switch_scores(spec, loss):
    """(before-switch mean, mean from 10 frames after the switch) of one learner over run seeds 0-11 (12
    worlds) after a +2.5 logit bias on buildings, under a named loss."""
    scenario = switch_scenario([0, 0, 0, 2.5, 0, 0, 0], after=35, loss=loss)
    late = slice(BEFORE + 10, None)  # after 10 frames of adaptation
    scores = []
    for seed in range(12):
        accuracy = episode(spec, scenario, seed)[0]
        scores.append((accuracy[:BEFORE].mean(), accuracy[late].mean()))
    return np.array(scores)


def test_adagrad_reset_after_an_abrupt_unary_bias_switch_under_the_thesis_loss():
    """Under the default loss (`thesis`: Table 4.1, one regulariser per window), over 12 run seeds (12
    worlds), a +2.5 logit bias on buildings costs the frozen Θ more than 0.3 of accuracy; 10 frames on,
    ADAGRAD-with-reset is ahead of it on average and by more than 0.1 on some worlds, but far from recovered.

    Measured: frozen 0.346, adagrad-reset 0.374 (per world 0.25–0.58; ahead by > 0.1 on worlds 3, 4 and 7,
    behind on 7 of 12), against 0.473 under the per-step reading (next test). After the switch the CQP at
    Θ = 1 labels most of every frame "building" (docs/learners.md). The trajectory is chaotic (a 1e-12
    change of Θ⁰ moves one world's result by a few points), so the claim is over worlds.
    """
    frozen = bias_switch_scores("frozen", "thesis")
    adaptive = bias_switch_scores("adagrad-reset", "thesis")
    print(f"\nthesis loss, seeds 0-11 — before switch: frozen {frozen[:, 0].mean():.3f}, adagrad-reset "
          f"{adaptive[:, 0].mean():.3f}; frames {BEFORE + 10}-49: frozen {frozen[:, 1].mean():.3f}, "
          f"adagrad-reset {adaptive[:, 1].mean():.3f}")
    assert frozen[:, 0].mean() > frozen[:, 1].mean() + 0.3, "the planted switch should hurt a fixed Θ"
    assert adaptive[:, 1].mean() > frozen[:, 1].mean()
    assert np.sum(adaptive[:, 1] > frozen[:, 1] + 0.1) >= 2, "clearly ahead on some worlds"
    assert adaptive[:, 1].max() < 0.8, "no full recovery on these worlds under this loss"


def test_adagrad_reset_after_an_abrupt_unary_bias_switch_under_the_per_step_regulariser():
    """The reading before `reg_share` (`thesis-per-step`: the whole regulariser at every step), on the same
    12 worlds: ADAGRAD-with-reset beats the frozen Θ by more than 0.1 on average and recovers fully on some.

    Measured: frozen 0.346, adagrad-reset 0.473 (per world 0.21–0.87; plain adagrad 0.473 too). The frozen
    Θ never steps, so its accuracy does not depend on the loss.
    """
    frozen = bias_switch_scores("frozen", "thesis")
    adaptive = bias_switch_scores("adagrad-reset", "thesis-per-step")
    print(f"\nper-step regulariser, seeds 0-11 — frames {BEFORE + 10}-49: frozen {frozen[:, 1].mean():.3f}, "
          f"adagrad-reset {adaptive[:, 1].mean():.3f}")
    assert adaptive[:, 1].mean() > frozen[:, 1].mean() + 0.1
    assert np.sum((adaptive[:, 1] > 0.8) & (frozen[:, 1] < 0.45)) >= 2, "full recovery on some worlds"


def test_reset_rule_fires_only_on_window_end_steps():
    """Algorithm 6's reset: with δ = 0.01 (ADAGRAD's steps fall below it after ~15 steady steps) it fires
    on every world, and only at the end of a window."""
    scenario = switch_scenario([0, 0, 0, 2.5, 0, 0, 0], after=35)
    for seed in (0, 1):
        _, learner, window_end, _ = episode("adagrad-reset:delta=0.01", scenario, seed)
        assert learner.state["resets"] >= 1
        assert all(window_end[s] for s in learner.state["reset_steps"])


def test_drift_detector_resets_adagrad_soon_after_a_planted_switch_and_not_before():
    scenario = switch_scenario([0, 3, 0, 3, 0, 0, 0], after=10)  # raises the loss about fourfold
    _, learner, _, switch_step = episode("drift-reset", scenario)
    resets = learner.state["reset_steps"]
    print(f"\nswitch window starts at step {switch_step}; drift resets at steps {resets}")
    assert switch_step is not None
    assert resets and all(s >= switch_step for s in resets)
    assert resets[0] <= switch_step + 25
