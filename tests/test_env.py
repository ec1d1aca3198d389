"""SegmentationStream: Gymnasium's checker, determinism, vector envs, Algorithm 6's window order and errors."""
import functools

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import cqp_env  # noqa: F401 - registers the env id
import learners
from cqp_env.online.env import SegmentationStream


@pytest.fixture
def scenario(tiny_scenario):
    """The shared tiny scenario as these tests run it: 4 + 4 frames of 120 superpixels, class 3 biased by 1.5, B = 3."""
    return functools.partial(tiny_scenario, frames=(4, 4), m=120, bias=1.5, B=3)


def rollout(env, learner, seed):
    """All observations, rewards and infos of one episode driven by `learner`."""
    obs, info = env.reset(seed=seed)
    learner.reset(obs["theta"])
    trace = [(obs, 0.0, info)]
    while True:
        obs, reward, terminated, truncated, info = env.step(learner.step(obs))
        trace.append((obs, reward, info))
        if terminated or truncated:
            return trace


def test_gymnasium_env_checker_passes(scenario):
    env = gym.make("cqp_env/SegmentationStream-v0", scenario=scenario())
    check_env(env.unwrapped, skip_render_check=True)


def test_same_seed_and_learner_give_identical_trajectories_and_other_seeds_differ(scenario):
    env = SegmentationStream(scenario())
    first = rollout(env, learners.make("adagrad"), seed=7)
    second = rollout(env, learners.make("adagrad"), seed=7)
    other = rollout(env, learners.make("adagrad"), seed=8)
    assert len(first) == len(second) == env.n_steps + 1
    for (o1, r1, i1), (o2, r2, i2) in zip(first, second):
        assert r1 == r2 and i1.keys() == i2.keys()
        for key in o1:
            np.testing.assert_array_equal(o1[key], o2[key])
    assert not all(np.array_equal(a[0]["theta"], b[0]["theta"]) for a, b in zip(first, other))


def test_windows_follow_algorithm_6(scenario):
    env = SegmentationStream(scenario(frames=(4, 3), B=3))
    trace = rollout(env, learners.make("frozen"), seed=0)
    n = 7
    assert env.n_steps == sum(min(3, w + 1) for w in range(n - 1))
    assert trace[0][2]["segmented"] and trace[0][2]["eval_frame"] == 0
    # walk the windows: each holds the last min(B, w+1) frames, served once each, in a shuffled order
    served, evaluated, _step = {}, [0], 0
    for obs, _, info in trace[:-1]:
        served.setdefault(info["window_frame"], []).append(info["frame"])
        assert bool(obs["window_end"]) == (len(served[info["window_frame"]]) == min(3, info["window_frame"] + 1))
    for obs, _, info in trace[1:]:
        if info.get("segmented"):
            evaluated.append(info["eval_frame"])
    assert evaluated == list(range(n))
    for w, frames in served.items():
        assert sorted(frames) == list(range(max(0, w - 2), w + 1))
    orders = [tuple(frames) for frames in served.values() if len(frames) == 3]
    assert any(o != tuple(sorted(o)) for o in orders), "windows are never shuffled"
    # the switch flag fires on the first step of the window of frame 4 (first of segment b) only
    switches = [info["window_frame"] for obs, _, info in trace[:-1] if obs["switch"]]
    assert switches == [4]
    assert [bool(o["after_switch"]) for o, _, i in trace[:-1]] == [i["window_frame"] >= 4 for o, _, i in trace[:-1]]
    assert trace[-1][2]["eval_frame"] == n - 1 and trace[-1][2]["eval_segment"] == "b"


def test_prequential_frame_is_segmented_with_theta_learned_before_it(scenario):
    from cqp_env.crf import solve
    from cqp_env.core.metrics import frame_metrics

    env = SegmentationStream(scenario(frames=(3, 3)))
    obs, info = env.reset(seed=3)
    learner = learners.make("adagrad", lr=0.2)
    learner.reset(obs["theta"])
    while True:
        obs, _, terminated, _, info = env.step(learner.step(obs))
        if info.get("segmented"):
            problem = env.scenario_frames.frame(info["eval_frame"]).problem
            labels = solve(problem, obs["theta"], method="cqp", max_iter=15).labels
            assert info["accuracy"] == pytest.approx(frame_metrics(problem, labels)["accuracy"])
        if terminated:
            break


def test_reward_is_minus_the_loss_after_the_update(scenario):
    from cqp_env.crf import loss

    env = SegmentationStream(scenario())
    obs, _ = env.reset(seed=0)
    problem = env.unwrapped.current_problem
    action = np.full(21, -0.05)
    _, reward, _, _, _ = env.step(action)
    assert reward == pytest.approx(-loss([problem], obs["theta"] + action, iterations=15))
    cheap = SegmentationStream(scenario(env={"reward": "before"}))
    obs, _ = cheap.reset(seed=0)
    _, reward, _, _, _ = cheap.step(action)
    assert reward == -obs["loss"][0]


def test_current_problem_accessor_and_observation_summaries(scenario):
    env = SegmentationStream(scenario())
    obs, info = env.reset(seed=0)
    problem = env.current_problem
    assert problem is env.current_scenario_frame.problem and problem.m == 120
    assert info["frame"] == env.current_scenario_frame.index
    agree = problem.agree[problem.agree >= 0]
    np.testing.assert_array_equal(obs["reference_counts"], np.bincount(agree, minlength=7))
    assert obs["reference_share"][0] == pytest.approx(len(agree) / problem.m)
    assert env.observation_space.contains(obs)


def test_bad_actions_and_options_raise_clear_errors(scenario):
    env = SegmentationStream(scenario())
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(21))
    env.reset(seed=0)
    bad = np.zeros(21)
    bad[4] = np.nan
    with pytest.raises(ValueError, match=r"non-finite entries at \[4\]"):
        env.step(bad)
    with pytest.raises(ValueError, match=r"shape \(21,\)"):
        env.step(np.zeros(20))
    _, _, _, _, info = env.step(np.full(21, 5.0))  # outside the action box: clipped, and said so
    assert info["action_clipped"] and np.all(env.theta == 2.0)
    with pytest.raises(TypeError, match="unknown option 'batch'"):
        SegmentationStream(scenario(), batch=3)
    with pytest.raises(ValueError, match="gradient must be one of"):
        SegmentationStream(scenario(), gradient="exact")
    with pytest.raises(ValueError, match="B must be an integer"):
        SegmentationStream(scenario(), B=0)
    with pytest.raises(ValueError, match="unknown keys \\['gamma'\\]"):
        SegmentationStream(scenario(), loss_weights={"gamma": 1.0})


def test_theta_is_clipped_to_its_limit(scenario):
    env = SegmentationStream(scenario(), theta_limit=1.5, max_delta=1.0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.full(21, 0.9))
    assert info["theta_clipped"] and np.all(env.theta == 1.5)


@pytest.mark.parametrize("vector", [gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv])
def test_vector_envs_match_single_envs(vector, scenario):
    make = lambda: gym.make("cqp_env/SegmentationStream-v0", scenario=scenario(frames=(3, 2), m=80))  # noqa: E731
    envs = vector([make, make])
    try:
        obs, infos = envs.reset(seed=[11, 12])
        singles = [SegmentationStream(scenario(frames=(3, 2), m=80)) for _ in range(2)]
        single_obs = [e.reset(seed=s)[0] for e, s in zip(singles, (11, 12))]
        rng = np.random.default_rng(0)
        for _ in range(4):
            for k in range(2):
                np.testing.assert_allclose(obs["theta"][k], single_obs[k]["theta"])
                np.testing.assert_allclose(obs["grad"][k], single_obs[k]["grad"])
            actions = rng.uniform(-0.05, 0.05, (2, 21))
            obs, rewards, *_ = envs.step(actions)
            for k in range(2):
                single_obs[k], reward, *_ = singles[k].step(actions[k])
                assert rewards[k] == pytest.approx(reward)
    finally:
        envs.close()


def test_eval_every_scores_only_every_kth_frame(scenario):
    env = SegmentationStream(scenario(frames=(3, 3), env={"eval_every": 2}))
    trace = rollout(env, learners.make("frozen"), seed=0)
    scored = [i["eval_frame"] for _, _, i in trace if i.get("segmented") and "accuracy" in i]
    unscored = [i["eval_frame"] for _, _, i in trace if i.get("segmented") and "accuracy" not in i]
    assert scored == [0, 2, 4] and unscored == [1, 3, 5]


def test_run_seed_chooses_the_worlds_of_a_scenario_with_a_range():
    """docs/design.md "Choosing worlds": under `worlds: evaluation`, run seed k gives segment i world 3000 + 10·k + i,
    and the problems drawn follow the world."""
    scenario = {"name": "ranged", "worlds": "evaluation",
                "segments": [{"name": "a", "problems": {"m": 60}, "frames": 3, "seed": 1},
                             {"name": "b", "problems": {"m": 60}, "frames": 3, "seed": 2}]}
    env = SegmentationStream(scenario)
    env.reset(seed=1)
    assert list(env.scenario_frames.world_seeds) == [3010, 3011]
    first = env.current_problem.unary.copy()
    env.reset(seed=2)
    assert list(env.scenario_frames.world_seeds) == [3020, 3021]
    assert not np.array_equal(env.current_problem.unary, first)
    env.reset()  # no seed: the same worlds as the last seeded reset
    assert list(env.scenario_frames.world_seeds) == [3020, 3021]


def test_every_env_attribute_is_declared_in_init(scenario):
    env = SegmentationStream(scenario())
    declared = set(vars(env))
    env.reset(seed=0)
    while not env.step(np.zeros(21))[2]:
        pass
    assert {name for name in set(vars(env)) - declared if not name.startswith("_np_random")} == set()  # gymnasium's own
