"""The closed-form local shape (cqp_env.perception.closed_form_shape) against LAPACK's eigh: within 1e-12 on
real and simulated scans and on covariances with every kind of repeated eigenvalue (which go to LAPACK)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.stats import special_ortho_group

from cqp_env.perception.closed_form_shape import closed_form_shape
from cqp_env.perception.laser_geometry import eigen_shape, lapack_shape
from cqp_env.perception.neighbour_covariance import neighbour_covariances

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def assert_near_lapack(covariance):
    expected, shape = lapack_shape(covariance), eigen_shape(covariance)
    assert np.array_equal(np.isnan(expected), np.isnan(shape))
    assert np.nanmax(np.abs(shape - expected), initial=0.0) <= 1e-12


def scan_covariances(xyz):
    distance, index = cKDTree(xyz).query(xyz, k=10, distance_upper_bound=0.5)
    covariance, count = neighbour_covariances(xyz, distance, index)
    return covariance[count >= 5]


def test_closed_form_is_lapack_on_a_real_scan():
    path = DATA / "kitti_object_000008" / "training" / "velodyne" / "000008.bin"
    if not path.exists():
        pytest.skip(f"{path}: the real KITTI object frame is absent")
    points = np.fromfile(path, np.float32).reshape(-1, 4)
    covariance = scan_covariances(np.asarray(points[points[:, 2] > -1.4, :3], np.float64))
    settled = closed_form_shape(covariance)[1]
    assert settled.mean() > 0.9  # the closed form does the work, LAPACK the few near-degenerate ones
    assert_near_lapack(covariance)


def test_closed_form_is_lapack_on_a_simulated_scan():
    from cqp_env.sources import open_source

    frame = open_source("synthetic:urban-traffic?seed=3000").frame(0)
    points = frame.points[(frame.points[:, 2] > -1.4) & (np.linalg.norm(frame.points[:, :3], axis=1) < 40)]
    assert_near_lapack(scan_covariances(np.asarray(points[:, :3], np.float64)))


@pytest.mark.parametrize("values", [(1.0, 0.3, 1e-6), (1.0, 0.5, 0.2), (2e-3, 1e-3, 4e-5), (1.0, 1.0, 1.0),
                                    (1.0, 1.0, 0.0), (1.0, 0.0, 0.0), (1.0, 0.4, 0.4), (1.0, 1.0, 0.3),
                                    (1.0, 1e-9, 0.0), (1.0, 0.5, 0.5 - 1e-9), (0.0, 0.0, 0.0)])
def test_closed_form_is_lapack_on_rotated_spectra(values):
    rotations = special_ortho_group.rvs(3, size=200, random_state=7)
    covariance = np.einsum("nij,j,nkj->nik", rotations, np.array(values), rotations)
    covariance = (covariance + covariance.transpose(0, 2, 1)) / 2  # exactly symmetric, as the neighbours' are
    distinct = min(values[0] - values[1], values[1] - values[2]) > 0.05 * values[0]
    settled = closed_form_shape(covariance)[1]
    assert settled.all() if distinct else not settled.any()
    assert_near_lapack(covariance)
