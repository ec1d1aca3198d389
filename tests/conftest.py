"""Fixtures shared by the test files: the tiny problems-level scenario most of them run — segment `a` of random
CRF problems, then (optionally) segment `b` whose class-3 unaries are biased — as a mapping or as a YAML file."""
from pathlib import Path

import pytest
import yaml


def tiny_mapping(name="tiny", frames=(3, 3), m=60, bias=2.0, B=2, iterations=15, env=None, world_seeds=(1, 2), **top):
    """The scenario as a mapping: one segment per entry of `frames` (at most two), env B/iterations plus `env`,
    and any top-level keys (learners, seeds, recovery_frames, …) as given; `iterations=None` leaves the env's default."""
    segments = [{"name": "a", "problems": {"m": m}, "frames": frames[0], "seed": world_seeds[0]}]
    if len(frames) > 1:
        segments.append({"name": "b", "problems": {"m": m, "bias": [0, 0, 0, bias, 0, 0, 0]}, "frames": frames[1],
                         "seed": world_seeds[1]})
    options = {"B": B} if iterations is None else {"B": B, "iterations": iterations}
    return {"name": name, "segments": segments, "env": {**options, **(env or {})}, **top}


@pytest.fixture(scope="session")
def tiny_scenario():
    """Factory of the tiny scenario's mapping (keywords as `tiny_mapping`)."""
    return tiny_mapping


@pytest.fixture
def tiny_scenario_file(tmp_path):
    """Factory writing the tiny scenario to `folder`/<name>.yaml (default the test's tmp_path); returns the path."""
    def write(folder=None, name="tiny", **changes) -> Path:
        path = Path(folder or tmp_path) / f"{name}.yaml"
        path.write_text(yaml.safe_dump(tiny_mapping(name, **changes), sort_keys=False))
        return path
    return write
