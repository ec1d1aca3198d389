"""cqp-env: online learning of a laser-constrained CRF's parameters on driving scenes, as a Gymnasium environment."""
from gymnasium.envs.registration import register, registry

from cqp_env.core.problem import FrameProblem

__all__ = ["FrameProblem"]
__version__ = "0.1.0"

if "cqp_env/SegmentationStream-v0" not in registry:
    # No max_episode_steps: an episode ends by itself after the scenario's last frame, a length known
    # beforehand (env.unwrapped.n_steps) that differs between scenarios; a TimeLimit would cut it short.
    register(id="cqp_env/SegmentationStream-v0", entry_point="cqp_env.online.env:SegmentationStream")
