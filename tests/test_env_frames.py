"""The env on real frames: three real KITTI object frames through the perception pipeline, and a missing
KITTI drive replaced by its simulated stand-in. Skipped without the data or the perception models."""
import warnings
from pathlib import Path

import numpy as np
import pytest

import learners
from cqp_env.online.env import SegmentationStream
from cqp_env.runs.runner import read_csv, run_one

ROOT = Path(__file__).resolve().parents[1]
KITTI_OBJECT = ROOT.parent / "shared" / "data" / "kitti_object"


def _models_or_skip():
    from cqp_env.perception.pipeline import PerceptionModels

    try:
        PerceptionModels.load()
    except FileNotFoundError as error:
        pytest.skip(f"perception models not installed: {error}")


def test_env_runs_on_real_kitti_frames(tmp_path):
    if not KITTI_OBJECT.is_dir():
        pytest.skip(f"real KITTI sample data absent ({KITTI_OBJECT})")
    _models_or_skip()
    scenario = {"name": "kitti_object", "env": {"B": 2},
                "segments": [{"name": "kitti", "source": f"kitti:{KITTI_OBJECT}", "stand_in": "synthetic:urban-traffic",
                              "frames": 3}]}
    env = SegmentationStream(scenario, cache_dir=tmp_path / "cache")
    obs, info = env.reset(seed=0)
    assert env.scenario_frames.substitutions == []  # the real data was used
    problem = env.current_problem
    assert problem.m > 500 and problem.superpixels is not None and problem.n_groups > 0
    frame = env.current_frame
    assert frame.image.shape[2] == 3 and frame.image.shape[:2] == problem.superpixels.shape
    assert len(frame.points) > 100000  # a real HDL-64E scan
    learner = learners.make("adagrad")
    learner.reset(obs["theta"])
    accuracies = [info.get("accuracy")]
    while True:
        obs, reward, terminated, _, info = env.step(learner.step(obs))
        assert np.isfinite(reward) and np.all(np.isfinite(obs["grad"]))
        if info.get("segmented"):
            accuracies.append(info.get("accuracy"))
        if terminated:
            break
    assert len(accuracies) == 3


def test_absent_drive_runs_on_its_simulated_stand_in(tmp_path):
    _models_or_skip()
    scenario = tmp_path / "standin.yaml"
    scenario.write_text("segments:\n  - {name: d, source: kitti:absent/2011_09_26_drive_0093_sync, "
                        "stand_in: synthetic:urban-traffic, frames: 2, seed: 3}\nenv: {B: 1}\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        summary = run_one(scenario, "frozen", 0, tmp_path / "out", progress=False)
    assert any("stand-in" in str(w.message) for w in caught)
    assert summary["stand_ins"][0]["stand_in"] == "synthetic:urban-traffic"
    assert summary["frames"] == 2 and 0.0 <= summary["accuracy"] <= 1.0
    # the frames it prepared are now a prepared: source of their own, read back unchanged
    prepared = {"name": "again", "env": {"B": 1},
                "segments": [{"name": "p", "source": f"prepared:{tmp_path / 'out' / '.cache' / 'prepared'}", "frames": 2}]}
    env = SegmentationStream(prepared)
    obs, info = env.reset(seed=0)
    frames = read_csv(tmp_path / "out" / "standin" / "frozen__seed0.csv")
    assert info["accuracy"] == pytest.approx(frames["accuracy"][0])
    assert env.current_frame.image.shape == (375, 1242, 3)  # rendered again from the manifest's spec


def test_drives_with_label_images_are_scored_on_pixels(tmp_path):
    _models_or_skip()
    from cqp_env.crf import solve
    from cqp_env.core.metrics import frame_metrics
    from cqp_env.sources.synthetic.writer import write_synthetic_drive

    drive = write_synthetic_drive("residential", tmp_path / "raw", frames=2, seed=2, progress=False)
    scenario = {"name": "written", "env": {"B": 1},
                "segments": [{"name": "d", "source": f"kitti:{drive}", "stand_in": "synthetic:residential", "frames": 2}]}
    env = SegmentationStream(scenario, cache_dir=tmp_path / "cache")
    _, info = env.reset(seed=0)
    assert env.scenario_frames.substitutions == []
    served = env.scenario_frames.frame(0)
    assert served.pixel_labels is not None and served.pixel_labels.shape == served.problem.superpixels.shape
    labels = solve(served.problem, env.theta, method="cqp", max_iter=env.options.iterations).labels
    on_pixels = frame_metrics(served.problem, labels, served.pixel_labels)
    assert info["accuracy"] == pytest.approx(on_pixels["accuracy"])
    assert info["accuracy"] != pytest.approx(frame_metrics(served.problem, labels)["accuracy"], abs=1e-9)
