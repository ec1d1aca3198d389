"""The numba SLIC (cqp_env.perception.slic_kernel) against OpenCV's, the reference it re-implements: the
same labels bit for bit on real, simulated and random images, at the pipeline's settings and others."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from cqp_env.perception.slic_kernel import slic_labels
from cqp_env.perception.superpixels import slic_superpixels

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def opencv_slic(lab, region_size, ruler, iterations, min_element_size):
    slic = cv2.ximgproc.createSuperpixelSLIC(lab, algorithm=cv2.ximgproc.SLIC, region_size=region_size,
                                             ruler=float(ruler))
    slic.iterate(iterations)
    slic.enforceLabelConnectivity(min_element_size)
    return slic.getLabels()


def lab_image(image, sigma=1.0):
    return cv2.cvtColor(cv2.GaussianBlur(image, (0, 0), sigma), cv2.COLOR_RGB2Lab)


def smooth_random_image(shape, seed):
    """Random colour blobs with noise: regions for SLIC to find, and ties to break."""
    rng = np.random.default_rng(seed)
    coarse = rng.integers(0, 256, (max(2, shape[0] // 12), max(2, shape[1] // 12), 3), dtype=np.uint8)
    image = cv2.resize(coarse, shape[::-1], interpolation=cv2.INTER_NEAREST).astype(np.int16)
    image += rng.integers(-12, 13, image.shape, dtype=np.int16)
    return np.clip(image, 0, 255).astype(np.uint8)


@pytest.mark.parametrize("shape, region_size, ruler, iterations, min_element_size", [
    ((375, 1242), 17, 20.0, 5, 20),   # the pipeline's settings on a KITTI-sized image
    ((370, 1226), 17, 20.0, 5, 20),   # an odometry size
    ((97, 131), 9, 10.0, 10, 25),     # the seed grid's remainder spread over the strips
    ((61, 45), 13, 35.0, 3, 100),     # strips that overshoot the image (negative remainder)
    ((40, 40), 5, 5.0, 1, 0),         # no connectivity pass
    ((33, 70), 40, 20.0, 2, 50),      # one strip
])
@pytest.mark.parametrize("seed", [0, 1])
def test_labels_are_opencvs_on_random_images(shape, region_size, ruler, iterations, min_element_size, seed):
    lab = lab_image(smooth_random_image(shape, seed))
    np.testing.assert_array_equal(slic_labels(lab, region_size, ruler, iterations, min_element_size),
                                  opencv_slic(lab, region_size, ruler, iterations, min_element_size))


def test_labels_are_opencvs_on_flat_and_noisy_images():
    """A flat image (every distance ties) and pure noise (no regions)."""
    flat = np.full((60, 90, 3), 128, np.uint8)
    noise = np.random.default_rng(3).integers(0, 256, (60, 90, 3), dtype=np.uint8)
    for image in (flat, noise):
        lab = cv2.cvtColor(image, cv2.COLOR_RGB2Lab)
        np.testing.assert_array_equal(slic_labels(lab, 8, 20.0, 5, 20), opencv_slic(lab, 8, 20.0, 5, 20))


def test_labels_are_opencvs_on_a_simulated_frame():
    from cqp_env.sources.synthetic import SyntheticDrive

    image = SyntheticDrive("residential", seed=3, horizontal_resolution_deg=2.0).frame(0).image
    lab = lab_image(image)
    np.testing.assert_array_equal(slic_labels(lab, 17, 20.0, 5, 20), opencv_slic(lab, 17, 20.0, 5, 20))


@pytest.mark.skipif(not (DATA / "kitti_unizg").is_dir(), reason=f"real KITTI frames (kitti_unizg) not found under {DATA}")
def test_superpixels_are_opencvs_on_real_frames():
    """slic_superpixels as it was with cv2.ximgproc, on real test frames of both odometry sizes."""
    for path in sorted((DATA / "kitti_unizg" / "test" / "image").glob("*.png"))[::4]:
        image = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
        height, width = image.shape[:2]
        step = int(round(np.sqrt(height * width / 1600)))
        segments = opencv_slic(lab_image(image), step, 20.0, 5, 20)
        present = np.bincount(segments.ravel()) > 0
        expected = (np.cumsum(present) - 1).astype(np.int32)[segments]
        superpixels, m = slic_superpixels(image)
        np.testing.assert_array_equal(superpixels, expected)
        assert m == int(present.sum())


def test_slic_labels_refuses_what_opencv_would_not_take():
    with pytest.raises(ValueError, match="H×W×3 uint8"):
        slic_labels(np.zeros((10, 10), np.uint8), 5, 20.0, 5, 20)
    with pytest.raises(ValueError, match="min_element_size"):
        slic_labels(np.zeros((10, 10, 3), np.uint8), 5, 20.0, 5, 101)


def pixel_by_pixel_seeds(planes, labels, n_seeds):
    """The centre update as it was: float32 sums pixel by pixel in raster order (np.add.at), then the means."""
    k = labels.ravel()
    rows, cols = np.divmod(np.arange(k.size), labels.shape[1])
    sums = np.zeros((n_seeds, 5), np.float32)
    for b, values in enumerate([*planes.reshape(3, -1), cols.astype(np.float32), rows.astype(np.float32)]):
        np.add.at(sums[:, b], k, values)
    size = np.maximum(np.bincount(k, minlength=n_seeds), 1).astype(np.float32)
    return sums / size[:, None]


@pytest.mark.parametrize("case", ["random runs", "single pixels", "one label", "frame"])
def test_seed_update_run_by_run_is_pixel_by_pixels(case):
    """_move_seeds' run-by-run sums give the pixel-by-pixel means bit for bit (a seed without pixels included)."""
    from cqp_env.perception.slic_kernel import _move_seeds

    rng = np.random.default_rng(3)
    if case == "frame":
        image = cv2.resize(smooth_random_image((96, 160), 5), (320, 120))
        lab = lab_image(image)
        labels = opencv_slic(lab, 10, 20, 1, 25).astype(np.int32)
    else:
        lab = rng.integers(0, 256, (40, 70, 3)).astype(np.uint8)
        labels = {"random runs": np.repeat(rng.integers(0, 30, (40, 14)), 5, axis=1),
                  "single pixels": rng.integers(0, 30, (40, 70)),
                  "one label": np.full((40, 70), 3)}[case].astype(np.int32)
    n_seeds = int(labels.max()) + 2  # the last seed has no pixels
    planes = np.ascontiguousarray(lab.transpose(2, 0, 1), dtype=np.float32)
    seeds, seeds_x, seeds_y = np.zeros((n_seeds, 3), np.float32), np.zeros(n_seeds, np.float32), np.zeros(n_seeds, np.float32)
    _move_seeds(planes, labels, seeds, seeds_x, seeds_y)
    expected = pixel_by_pixel_seeds(planes, labels, n_seeds)
    np.testing.assert_array_equal(np.column_stack([seeds, seeds_x, seeds_y]).view(np.uint32), expected.view(np.uint32))


def opencv_connectivity(labels, n_labels, min_element_size):
    """enforceLabelConnectivity as OpenCV writes it, in Python: pieces grown from (x, y) stacks in raster order."""
    height, width = labels.shape
    smallest = max(3, (height * width // n_labels) // int(np.float32(100.0) / np.float32(min_element_size) + np.float32(0.5)))
    out = np.full((height, width), -1)
    label = adjacent = 0
    for j in range(height):
        for k in range(width):
            if out[j, k] >= 0:
                continue
            out[j, k], piece = label, [(k, j)]
            for dx, dy in ((-1, 0), (0, -1), (1, 0), (0, 1)):
                x, y = k + dx, j + dy
                if 0 <= x < width and 0 <= y < height and out[y, x] >= 0:
                    adjacent = out[y, x]
            for x0, y0 in piece:  # grows while it is read
                for dx, dy in ((-1, 0), (0, -1), (1, 0), (0, 1)):
                    x, y = x0 + dx, y0 + dy
                    if 0 <= x < width and 0 <= y < height and out[y, x] < 0 and labels[y, x] == labels[j, k]:
                        out[y, x] = label
                        piece.append((x, y))
            if len(piece) <= smallest:
                for x, y in piece:
                    out[y, x] = adjacent
                label -= 1
            label += 1
    return out


@pytest.mark.parametrize("seed", range(6))
def test_connectivity_pass_is_opencvs_on_random_label_maps(seed):
    """_enforce_connectivity (flat indices, one queue) numbers and merges pieces as OpenCV's pass does, on maps
    of many small pieces, a single row or column and one label."""
    from cqp_env.perception.slic_kernel import _enforce_connectivity

    rng = np.random.default_rng(seed)
    shapes = [(23, 31), (1, 40), (40, 1), (17, 17)]
    for shape in shapes:
        for labels in (rng.integers(0, 4, shape), np.repeat(rng.integers(0, 9, (shape[0], -(-shape[1] // 3))), 3, axis=1)[:, :shape[1]],
                       np.zeros(shape)):
            labels = labels.astype(np.int32)
            for n_labels, min_element_size in ((9, 25), (2, 100), (40, 1)):
                np.testing.assert_array_equal(_enforce_connectivity(labels, n_labels, min_element_size),
                                              opencv_connectivity(labels, n_labels, min_element_size))
