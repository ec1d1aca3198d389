"""One Algorithm-6 frame of SegmentationStream (docs/env_runner.md): B = 10 learner updates and the next frame
segmented, m = 1600 problems drawn beforehand (as prepared frames would be), for each reward timing."""
import pytest

import learners
from cqp_env.online.env import SegmentationStream

B, WARM_FRAMES = 10, 10


def scenario(frames: int, reward: str) -> dict:
    return {"name": "timing", "segments": [{"name": "a", "problems": {"m": 1600}, "frames": frames, "seed": 1}],
            "env": {"B": B, "gradient": "autodiff", "reward": reward}}


@pytest.mark.parametrize("reward", ["before", "after"])
def test_env_frame(timed, reward):
    rounds = 3
    env = SegmentationStream(scenario(WARM_FRAMES + rounds + 2, reward))
    obs, _ = env.reset(seed=0)
    drawn = [env.scenario_frames.frame(i) for i in range(len(env.scenario_frames))]
    env.scenario_frames.frame = drawn.__getitem__
    learner = learners.make("adagrad")
    learner.reset(obs["theta"])
    state = {"obs": obs}
    for _ in range(sum(min(B, w + 1) for w in range(WARM_FRAMES))):  # the window filled first
        state["obs"], *_ = env.step(learner.step(state["obs"]))

    def frame():
        for _ in range(B):
            state["obs"], *_ = env.step(learner.step(state["obs"]))

    timed.pedantic(frame, rounds=rounds)
