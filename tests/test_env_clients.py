"""Clients of SegmentationStream: Gymnasium's checker and wrappers, vector envs, LearningRateControl and
stable-baselines3's agents, each trained a few hundred steps unmodified."""
import doctest
import warnings

import gymnasium as gym
import numpy as np
import pytest
import stable_baselines3 as sb3
import yaml
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import FlattenObservation

import cqp_env.wrappers  # also registers the env id
import learners
from cqp_env.online.env import SegmentationStream
from cqp_env.scenarios import SHIPPED_DIR
from cqp_env.wrappers import OBSERVATION_KEYS, LearningRateControl

SCENARIOS = SHIPPED_DIR
ENV_ID = "cqp_env/SegmentationStream-v0"


def short_scenario(frames=6):
    """problems_switch_small with `frames` frames per segment: 45-step episodes, so several end in a test."""
    spec = yaml.safe_load((SCENARIOS / "problems_switch_small.yaml").read_text())
    for segment in spec["segments"]:
        segment["frames"] = frames
    return spec


def control(**options):
    return LearningRateControl(gym.make(ENV_ID, scenario=short_scenario()), **options)


def test_check_env_passes_on_a_shipped_scenario_without_options_or_warnings():
    env = gym.make(ENV_ID, scenario=str(SCENARIOS / "problems_gradual_small.yaml"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def test_observation_boxes_are_at_least_1d_and_timings_are_opt_in():
    env = SegmentationStream(short_scenario())
    obs, info = env.reset(seed=0)
    for key, space in env.observation_space.items():
        assert isinstance(space, gym.spaces.Discrete) or len(space.shape) >= 1, key
    assert env.observation_space.contains(obs) and obs["loss"].shape == (1,)
    timings = {"grad_time", "reward_time", "segment_time"}
    assert not timings & env.step(np.zeros(21))[4].keys()
    timed = SegmentationStream(short_scenario(), record_timing=True)
    timed.reset(seed=0)
    assert {"grad_time", "reward_time"} <= timed.step(np.zeros(21))[4].keys()


def test_flatten_observation_round_trips_the_dict():
    env = FlattenObservation(gym.make(ENV_ID, scenario=short_scenario()))
    flat, _ = env.reset(seed=0)
    space = env.unwrapped.observation_space
    assert env.observation_space.contains(flat) and flat.shape == (gym.spaces.flatdim(space),)
    restored = gym.spaces.unflatten(space, flat)
    np.testing.assert_array_equal(restored["theta"], np.ones(21))
    assert restored["loss"].shape == (1,)


def test_learning_rate_control_passes_check_env():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*different from the unwrapped version")  # it is a wrapper
        check_env(control())


def test_stable_baselines3_checker_is_quiet_on_learning_rate_control():
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(control(), warn=True)


def test_normalised_action_maps_to_the_log_multiplier_through_zero():
    env = control(log_range=(-2.0, 0.5))
    assert env.action_space.low[0] == -1 and env.action_space.high[0] == 1
    assert [env.log_multiplier(a) for a in (-1.0, -0.5, 0.0, 0.5, 1.0, 7.0)] == [-2.0, -1.0, 0.0, 0.25, 0.5, 0.5]


def _diverging(mode):
    env = gym.make(ENV_ID, scenario=short_scenario(), max_delta=1e6, theta_limit=1e300, on_divergence=mode)
    env.reset(seed=0)
    with np.errstate(over="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return env.step(np.full(21, 1e5))  # exp(Θ) of the regulariser overflows


def test_divergence_raises_by_default_and_ends_the_episode_with_the_penalty_when_asked():
    with pytest.raises(FloatingPointError, match="not finite"):
        _diverging("raise")
    obs, reward, terminated, truncated, info = _diverging("end")
    assert terminated and not truncated and reward == -1000.0 and info["diverged"]
    assert np.isfinite(obs["loss"]).all() and not obs["grad"].any()


def test_action_scales_the_base_learners_step():
    env = control(learner="adagrad:lr=0.05")
    env.reset(seed=3)
    raw = SegmentationStream(short_scenario())
    obs, _ = raw.reset(seed=3)
    base = learners.make("adagrad", lr=0.05)
    base.reset(obs["theta"])
    for action, multiplier in ((-1 / 3, 0.1), (5.0, 10.0)):  # ℓ(−1/3) = −1; 5 lies outside [-1, 1]: clipped to 1
        delta = multiplier * base.step(obs)
        env.step(np.array([action], dtype=np.float32))
        obs, *_ = raw.step(delta)
        np.testing.assert_allclose(env.unwrapped.theta, raw.theta, rtol=1e-6)
    with pytest.raises(ValueError, match="one finite log10 multiplier"):
        env.step([np.nan])


def test_observation_vector_and_accuracy_reward_follow_the_env():
    """Action 0 is the base learner alone: the wrapper's vector matches a raw env driven by that learner."""
    env = control(reward="accuracy", trend_decay=0.5)
    raw = SegmentationStream(short_scenario())
    base = learners.make("adagrad")
    obs, _ = env.reset(seed=0)
    raw_obs, _ = raw.reset(seed=0)
    base.reset(raw_obs["theta"])
    at = {key: i for i, key in enumerate(OBSERVATION_KEYS)}
    average, steps = None, 0
    while True:
        loss = raw_obs["loss"][0]
        expected = {"loss": loss, "loss_trend": 0.0 if average is None else loss - average,
                    "grad_norm": np.linalg.norm(raw_obs["grad"]), "progress": steps / raw.n_steps,
                    **{key: raw_obs[key] for key in ("window_end", "switch", "after_switch")},
                    **{key: raw_obs[key][0] for key in ("reference_share", "unary_confidence")}}
        for key, value in expected.items():
            assert obs[at[key]] == pytest.approx(value, rel=1e-6, abs=1e-6), key
        average = loss if average is None else 0.5 * average + 0.5 * loss
        if steps == raw.n_steps:
            break
        obs, reward, terminated, truncated, info = env.step([0.0])
        raw_obs, _, raw_terminated, _, raw_info = raw.step(base.step(raw_obs))
        steps += 1
        assert env.observation_space.contains(obs) and not truncated and terminated == raw_terminated
        assert reward == raw_info.get("accuracy", 0.0) and ("accuracy" in raw_info) == raw_info.get("segmented", False)
    assert terminated and reward > 0  # the last step ends a window: the last frame's accuracy


def test_wrapper_docstring_example_runs():
    result = doctest.testmod(cqp_env.wrappers)
    assert result.attempted and not result.failed


@pytest.mark.parametrize("options, message", [({"reward": "f1"}, "reward must be one of"),
                                               ({"log_range": (1, -3)}, "log_range must be two finite numbers"),
                                               ({"log_range": (0.5, 1)}, "low < 0 < high"),
                                               ({"log_range": 2}, "log_range must be two finite numbers"),
                                               ({"trend_decay": 1.0}, r"trend_decay must lie in \[0, 1\)")])
def test_learning_rate_control_rejects_bad_arguments(options, message):
    with pytest.raises(ValueError, match=message):
        control(**options)


@pytest.mark.parametrize("vector", [gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv])
def test_vector_envs_of_learning_rate_control_match_single_ones(vector):
    envs = vector([control, control])
    try:
        obs, _ = envs.reset(seed=[5, 6])
        singles = [control() for _ in range(2)]
        single_obs = [env.reset(seed=s)[0] for env, s in zip(singles, (5, 6))]
        actions = np.random.default_rng(0).uniform(-1, 1, (6, 2, 1)).astype(np.float32)
        for step_actions in actions:
            np.testing.assert_array_equal(obs, np.stack(single_obs))
            obs, rewards, *_ = envs.step(step_actions)
            for k, env in enumerate(singles):
                single_obs[k], reward, *_ = env.step(step_actions[k])
                assert rewards[k] == reward
    finally:
        envs.close()


def _trained(model):
    """Train a few hundred steps (several short episodes) and check the policy answers inside the action box."""
    model.learn(256)
    assert len(model.ep_info_buffer) >= 2
    env = model.get_env()
    action, _ = model.predict(env.reset(), deterministic=True)
    assert env.action_space.contains(action[0])


@pytest.mark.parametrize("algorithm", ["PPO", "A2C", "SAC"])
def test_stable_baselines3_agents_train_on_learning_rate_control(algorithm):
    small = {"PPO": {"n_steps": 64, "batch_size": 32, "n_epochs": 2}, "A2C": {"n_steps": 8},
             "SAC": {"learning_starts": 64, "batch_size": 32, "buffer_size": 1000, "train_freq": 4,
                     "policy_kwargs": {"net_arch": [32, 32]}}}[algorithm]
    _trained(getattr(sb3, algorithm)("MlpPolicy", control(), seed=0, **small))


@pytest.mark.parametrize("route", ["PPO on FlattenObservation", "SAC with MultiInputPolicy"])
def test_stable_baselines3_agents_train_on_the_raw_env(route):
    """ΔΘ itself as the action (a 21-d Box; max_delta 0.1 keeps exploration from throwing Θ far away)."""
    env = gym.make(ENV_ID, scenario=short_scenario(), max_delta=0.1)
    if route.startswith("PPO"):
        model = sb3.PPO("MlpPolicy", FlattenObservation(env), n_steps=64, batch_size=32, n_epochs=2, seed=0)
    else:
        model = sb3.SAC("MultiInputPolicy", env, learning_starts=64, batch_size=32, buffer_size=1000, train_freq=4,
                        policy_kwargs={"net_arch": [32, 32]}, seed=0)
    _trained(model)
