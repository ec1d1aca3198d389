"""SegmentationStream's frame-only observation entries, computed once per frame, match the served frame every step."""
import numpy as np

import learners
from cqp_env.online.env import SegmentationStream


def test_cached_frame_summaries_match_the_served_frame_on_every_step():
    scenario = {"name": "obs", "segments": [
        {"name": "a", "problems": {"m": 100, "reference_share": 0.4}, "frames": 4, "seed": 1},
        {"name": "b", "problems": {"m": 140, "reference_share": 0.1, "bias": [0, 0, 2, 0, 0, 0, 0]}, "frames": 3, "seed": 2}],
        "env": {"B": 3, "iterations": 5, "reward": "before"}}
    env = SegmentationStream(scenario)
    obs, _ = env.reset(seed=0)
    learner = learners.make("adagrad")
    learner.reset(obs["theta"])
    served = set()
    while True:
        problem = env.current_problem
        agree = problem.agree[problem.agree >= 0]
        unary = problem.unary / problem.unary.sum(1, keepdims=True)
        np.testing.assert_array_equal(obs["reference_counts"], np.bincount(agree, minlength=7))
        assert obs["reference_share"][0] == len(agree) / problem.m
        assert np.isclose(obs["unary_confidence"][0], unary.max(1).mean(), rtol=1e-12, atol=0)
        served.add(env.current_scenario_frame.index)
        obs["reference_counts"][:] = -1.0  # a learner writing into its observation does not reach the cache
        obs, _, terminated, _, _ = env.step(learner.step(obs))
        if terminated:
            break
    assert served == set(range(6))  # every frame but the last is served, most of them in several windows
    assert len(env._summaries) <= 3  # only the current window's frames are kept
