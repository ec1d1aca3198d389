"""The hindsight oracle at its default budget (docs/oracle.md): the fixed Θ fitted on a problem-level segment's
ground truth, with the loss oracle beside it, for 30 frames of m = 1600."""
import tempfile

from cqp_env.oracle import scenario_oracles

SEGMENT = {"name": "timing_oracle", "env": {"B": 5},
           "segments": [{"name": "drive_0071", "frames": 30, "seed": 71,
                         "problems": {"m": 1600, "class_mix": [4, 1, 0.6, 1.3, 1, 0.3, 1],
                                      "bias": [0, 0, 1.0, 2.0, 0, 0, 0]}}]}


def test_oracle_fit(timed):
    with tempfile.TemporaryDirectory() as cache:
        timed.pedantic(scenario_oracles, (SEGMENT,), {"seed": 0, "cache_dir": cache, "progress": False}, rounds=1)
