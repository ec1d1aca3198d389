"""Perception of one frame (docs/perception_image.md, "Speed"): `prepare_frame` at full resolution, with its
ratio to scikit-image's SLIC alone on the same frame timed before every round (the load decides the seconds,
much less the ratio); a frame of the simulated world rendered."""
from pathlib import Path

import pytest

from cqp_env.perception.pipeline import PerceptionModels, PerceptionSettings, prepare_frame
from cqp_env.sources import open_source

from conftest import reference

KITTI_OBJECT = Path(__file__).resolve().parents[3] / "shared" / "data" / "kitti_object"
SOURCES = {"kitti-object": str(KITTI_OBJECT), "simulated": "synthetic:urban-traffic?frames=1&seed=3000"}


@pytest.fixture(scope="module", params=sorted(SOURCES))
def frame(request):
    if request.param == "kitti-object" and not KITTI_OBJECT.exists():
        pytest.skip(f"{KITTI_OBJECT}: the real KITTI object frames are absent")
    return open_source(SOURCES[request.param]).frame(0)


def test_prepare_frame(timed, frame):
    from skimage.segmentation import slic  # scikit-image: a test dependency, the reference SLIC

    settings = PerceptionSettings()
    models = PerceptionModels.load()
    prepare_frame(frame, settings, models)  # warm-up: torch and the compiled loops start on first use
    setup, finish = reference(timed, "skimage_slic",
                              lambda: slic(frame.image, n_segments=1600, compactness=20.0, start_label=0))
    timed.pedantic(prepare_frame, (frame, settings, models), setup=setup, rounds=3)
    finish()


def test_render_simulated_frame(timed):
    timed.pedantic(lambda: open_source(SOURCES["simulated"]).frame(0), rounds=2)
