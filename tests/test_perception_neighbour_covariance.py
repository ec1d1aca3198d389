"""The compiled neighbour covariances (cqp_env.perception.neighbour_covariance) against the numpy form they
replaced, kept here as the reference: the covariances and local_shape the same bit for bit."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from cqp_env.perception.laser_geometry import eigen_shape, local_shape
from cqp_env.perception.neighbour_covariance import neighbour_covariances

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def numpy_covariances(xyz, distance, index):
    """local_shape's covariances as they were: the neighbours gathered (N×k×3), centred, then einsum."""
    found = np.isfinite(distance)
    count = found.sum(1)
    near = np.vstack([xyz, np.zeros((1, 3))])[index] * found[..., None]  # index len(xyz) = none found
    centred = (near - (near.sum(1) / count[:, None])[:, None]) * found[..., None]
    return np.einsum("nki,nkj->nij", centred, centred) / count[:, None, None], count


def assert_same_covariances(xyz, k, radius):
    distance, index = cKDTree(xyz).query(xyz, k=k, distance_upper_bound=radius)
    distance, index = distance.reshape(len(xyz), -1), index.reshape(len(xyz), -1)
    covariance, count = neighbour_covariances(xyz, distance, index)
    expected, expected_count = numpy_covariances(xyz, distance, index)
    assert covariance.tobytes() == expected.tobytes() and np.array_equal(count, expected_count)
    shape = eigen_shape(expected)
    shape[expected_count < 5] = np.nan
    assert local_shape(xyz, k, radius).tobytes() == shape.tobytes()


@pytest.mark.parametrize("k, radius", [(10, 0.5), (1, 0.5), (3, 2.0), (25, 0.3), (40, np.inf)])
def test_covariances_are_the_numpy_ones_on_random_clouds(k, radius):
    rng = np.random.default_rng(k)
    xyz = np.vstack([rng.normal(size=(1500, 3)) * 2.0, rng.uniform(-20, 20, (300, 3))])
    xyz[:50] = xyz[50:100]  # duplicated points: ties in the neighbours' distances
    assert_same_covariances(xyz, k, radius)


def test_covariances_are_the_numpy_ones_on_a_lattice():
    grid = np.stack(np.meshgrid(np.arange(12), np.arange(12), np.arange(3)), -1).reshape(-1, 3) * 0.2
    assert_same_covariances(grid.astype(np.float64), 10, 0.5)


def test_covariances_are_the_numpy_ones_on_a_real_scan():
    folder = DATA / "kitti_object_000008" / "training" / "velodyne"
    if not folder.exists():
        pytest.skip(f"{folder}: the real KITTI object frame is absent")
    points = np.fromfile(folder / "000008.bin", np.float32).reshape(-1, 4)
    near = points[np.linalg.norm(points[:, :3], axis=1) <= 30.0]
    assert_same_covariances(np.asarray(near[:, :3], np.float64), 10, 0.5)
