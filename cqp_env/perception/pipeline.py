"""Frame → FrameProblem (Figures 3.1 and 4.1): superpixels, features, pLDA, FCN, fusion, graph, laser segments, references.

`PerceptionSettings` holds every knob and a stable hash for cache keys; `PerceptionModels` the two
classifiers (a shipped model set, `simulated` or `real`, or files given) and a digest of their files. `prepare_frame` records per-stage timings in `problem.meta`.
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
import yaml

from cqp_env.core.classes import N_CLASSES
from cqp_env.perception.association import LaserAssociation, associate_superpixels
from cqp_env.perception.clusters import euclidean_clusters
from cqp_env.perception.features import colour_features, superpixel_features, texture_features
from cqp_env.perception.graph import build_graph, graph_layout
from cqp_env.perception.ground_truth import superpixel_ground_truth
from cqp_env.perception.ground import GroundPlane, GroundPlaneError, fit_ground_plane, nominal_ground_plane
from cqp_env.perception.laser_geometry import local_shape, pixel_rays, sky_view, superpixel_laser_stats
from cqp_env.perception.projection import ImageProjection, project_to_image
from cqp_env.perception.references import agree_labels, differ_sets
from cqp_env.perception.superpixels import slic_superpixels, superpixel_centroids, superpixel_sizes
from cqp_env.perception.threads import blas_threads
from cqp_env.perception.unary import fuse_unaries
from cqp_env.core.problem import FrameProblem
# the models (fcn: torch, plda: scikit-learn) are imported inside the functions that use them: they take seconds
# to load and `cqp-env --help` must not pay for it

# bump when a change alters the problems built from the same settings (2: OpenCV SLIC, numpy RANSAC; 3: the
# per-superpixel laser geometry `laser_stats`, every other field as in 2; 4: pLDA's product in one BLAS thread, so
# that its last bits no longer depend on the cores of the machine that prepares: pLDA and the unaries change by
# ~1e-12, no label; kept at 4 for the closed-form local shape, whose laser_stats columns differ from LAPACK's by
# ≤ 3.2e-14 with every other field the same bits, docs/perception_laser.md)
PIPELINE_VERSION = 4


@dataclass(frozen=True)
class PerceptionSettings:
    """All knobs of the perception pipeline, validated on construction (thesis values where it gives them)."""

    n_segments: int = 1600  # SLIC superpixels (~1600 on a 375×1242 image)
    compactness: float = 20.0
    neighbours: float = 10.0  # ζ of Eq. 3.2 chosen for this mean number of neighbours
    fcn_min_share: float = 0.5  # share of a superpixel the FCN class must cover to vote
    ground_distance: float = 0.2  # RANSAC inlier distance (m)
    ground_height: float = -1.73  # expected plane height in the Velodyne frame (m)
    ground_height_tolerance: float = 0.5
    ground_max_tilt_deg: float = 12.0
    ground_fallback: bool = True  # no acceptable plane: use z = ground_height instead of failing
    cluster_radius: float = 0.4  # d_n of Algorithm 4 (m)
    cluster_min_points: int = 150  # §3.3.4: only clusters with more than 150 points
    max_range: float = 80.0  # laser points farther than this (m) are ignored
    min_depth: float = 0.5  # points nearer to the camera than this (m) are not projected
    segment_min_points: int = 3  # a superpixel joins a laser segment with ≥ this many of its points
    segment_min_share: float = 0.5  # ... that are ≥ this share of all its laser points
    seed: int = 0  # RANSAC sampling
    laser_top_deg: float = 2.0  # elevation of the top laser ring (HDL-64E: +2° to −24.8°); above it no return is no evidence
    shape_neighbours: int = 10  # points whose covariance gives a laser point's local shape (laser_geometry)
    shape_radius: float = 0.5  # ... found within this distance (m)

    def __post_init__(self):
        positive = ("n_segments", "compactness", "neighbours", "ground_distance", "ground_height_tolerance",
                    "ground_max_tilt_deg", "cluster_radius", "cluster_min_points", "max_range", "segment_min_points",
                    "shape_neighbours", "shape_radius")
        for f in fields(self):
            value = getattr(self, f.name)
            kind = bool if f.type == "bool" else int if f.type == "int" else float
            if kind is bool and not isinstance(value, bool):
                raise ValueError(f"PerceptionSettings.{f.name} must be true or false, got {value!r}")
            if kind is int and (isinstance(value, bool) or not float(value).is_integer()):
                raise ValueError(f"PerceptionSettings.{f.name} must be an integer, got {value!r}")
            if kind is float and (isinstance(value, bool) or not np.isfinite(float(value))):
                raise ValueError(f"PerceptionSettings.{f.name} must be a finite number, got {value!r}")
            if kind is not bool:
                object.__setattr__(self, f.name, kind(value))
            if f.name in positive and not getattr(self, f.name) > 0:
                raise ValueError(f"PerceptionSettings.{f.name} must be > 0, got {value!r}")
        for name in ("fcn_min_share", "segment_min_share"):
            if not 0 < getattr(self, name) <= 1:
                raise ValueError(f"PerceptionSettings.{name} must lie in (0, 1], got {getattr(self, name)!r}")
        if self.min_depth < 0 or self.seed < 0:
            raise ValueError(f"PerceptionSettings.min_depth and seed must be ≥ 0, got {self.min_depth!r}, {self.seed!r}")

    @classmethod
    def from_mapping(cls, values: dict, where: str = "settings") -> "PerceptionSettings":
        """Build from a dict (e.g. YAML); unknown keys are an error naming `where` and the key."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"{where}: unknown perception setting(s) {unknown} (known: {', '.join(sorted(known))})")
        return cls(**values)

    def to_dict(self) -> dict:
        return asdict(self)

    @property
    def hash(self) -> str:
        """Stable 16-hex-digit digest of the settings and the pipeline version."""
        text = json.dumps({"settings": self.to_dict(), "pipeline": PIPELINE_VERSION}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


MODEL_SETS_FILE = Path(__file__).parent / "models" / "model_sets.yaml"


@functools.cache
def model_sets() -> dict:
    """The shipped model sets (cqp_env/perception/models/model_sets.yaml): name -> {"pLDA": path, "FCN": path or
    None}. `simulated` is fitted on the simulated world, `real` on real KITTI frames; a source's `provenance`
    names the set its frames get by default. Read once per process: the file is package data."""
    with open(MODEL_SETS_FILE) as handle:
        entries = yaml.safe_load(handle)
    folder = MODEL_SETS_FILE.parent
    return {name: {"pLDA": folder / entry["plda"], "FCN": None if entry.get("fcn") is None else folder / entry["fcn"]}
            for name, entry in entries.items()}


class PerceptionModels:
    """The pLDA unary classifier and the foreground FCN (None: no FCN votes), with a digest of their files and
    `record`, what ran: {"set": the model set's name, "pLDA": file, "FCN": file or None}."""

    def __init__(self, plda, fcn, digest: str, record: dict | None = None):
        self.plda, self.fcn, self.digest = plda, fcn, digest
        self.record = record or {"set": None, "pLDA": None, "FCN": None}

    @classmethod
    def load(cls, plda_path=None, fcn_path=None, use_fcn: bool = True, model_set: str = "simulated") -> "PerceptionModels":
        """Load the model files: those of shipped `model_set` ("simulated" or "real"), or the files given.

        `use_fcn=False` leaves the FCN out: unaries are the pLDA posteriors and S_1, S_6 of Eq. 4.6 stay empty
        (a model set without an FCN leaves it out too).
        """
        from cqp_env.perception import fcn, plda

        paths = model_paths(plda_path, fcn_path, use_fcn, model_set)
        record = {"set": model_set, "pLDA": str(paths["pLDA"]), "FCN": str(paths["FCN"]) if "FCN" in paths else None}
        return cls(plda.PLDA.load(paths["pLDA"]), fcn.ForegroundFCN.load(paths["FCN"]) if "FCN" in paths else None,
                   models_digest(paths), record)


def model_paths(plda_path=None, fcn_path=None, use_fcn: bool = True, model_set: str = "simulated") -> dict:
    """{"pLDA": path[, "FCN": path]} of the model files (default: those of shipped `model_set`); a missing one is an
    error."""
    sets = model_sets()
    if model_set not in sets:
        raise ValueError(f"model set {model_set!r} is not shipped (known: {', '.join(sets)})")
    shipped = sets[model_set]
    paths = {"pLDA": Path(plda_path) if plda_path else shipped["pLDA"]}
    if use_fcn and (fcn_path or shipped["FCN"]):
        paths["FCN"] = Path(fcn_path) if fcn_path else shipped["FCN"]
    for name, path in paths.items():
        if not path.is_file():
            raise FileNotFoundError(f"{path}: {name} model file not found (train one with `cqp-env train` / `train-fcn`)")
    return paths


def models_digest(paths: dict) -> str:
    """16-hex-digit digest of the model files' bytes: what prepared frames and run results are keyed by."""
    return hashlib.sha256(b"".join(Path(path).read_bytes() for path in paths.values())).hexdigest()[:16]


def prepare_frame(frame, settings: PerceptionSettings, models: PerceptionModels) -> FrameProblem:
    """Build one frame's CRF problem; `meta` holds provenance, laser statistics and seconds per stage.

    The laser side up to the association (ground plane and projection, then clusters and local shape beside
    each other) and the FCN need no superpixels, so they run in side threads beside SLIC and the features, and so
    do the texture histograms and the graph's layout (edges, mean colours) beside the colour features (OpenCV,
    numpy, scipy, torch and the compiled loops release the GIL); the problem is the same bit for bit as when the
    stages run one after another.
    A stage's seconds are its own work, wherever it ran, so they add up to more than the frame's time.
    RANSAC's one-thread BLAS limit holds for the whole process while it runs, so frames are prepared in
    parallel by processes (cache.prepare_source), not by threads of one process.
    """
    from cqp_env.perception.fcn import superpixel_vote

    timings = {}
    clock = time.perf_counter()

    def lap(stage, beside=0.0, waited=0.0):
        nonlocal clock
        now = time.perf_counter()
        timings[stage] = round(now - clock - waited + beside, 4)
        clock = now

    image = frame.image
    pool = _side_threads()
    laser_job = pool.submit(_timed, _laser_side, pool, frame, image.shape[:2], settings) if frame.has_scan else None
    fcn_job = None if models.fcn is None else pool.submit(_timed, models.fcn.predict, image)
    superpixels, m = slic_superpixels(image, settings.n_segments, settings.compactness)
    size = superpixel_sizes(superpixels, m)
    centroids = superpixel_centroids(superpixels, m)
    lap("slic")
    texture_job = pool.submit(_timed, texture_features, image, centroids)
    layout_job = pool.submit(_timed, graph_layout, image, superpixels, m, centroids, size, settings.neighbours)
    colour = colour_features(image, superpixels, m, size)
    (texture, texture_seconds), texture_wait = _joined(texture_job)
    features = superpixel_features(image, superpixels, m, centroids, size, texture=texture, colour=colour)
    lap("features", beside=texture_seconds, waited=texture_wait)
    # ground and clusters joined before pLDA's product: RANSAC's BLAS limit is process-wide and restores the default
    # on its exit (the local shape may run on: its 3×3 eigh takes one thread whatever the limit)
    (scan_parts, laser_seconds), laser_wait = _joined(laser_job) if laser_job else ((None, 0.0), 0.0)
    with blas_threads(1):  # BLAS's thread count changes the product's last bits: one, whatever the machine's cores
        plda = models.plda.predict_proba(features)
    fcn_seconds = fcn_wait = 0.0
    if fcn_job is None:
        fcn = np.full(m, -1, dtype=np.int64)
    else:
        (foreground, fcn_seconds), fcn_wait = _joined(fcn_job)
        fcn = superpixel_vote(foreground, superpixels, m, settings.fcn_min_share)
    unary = fuse_unaries(plda, fcn)
    lap("classifiers", beside=fcn_seconds, waited=laser_wait + fcn_wait)
    (layout, layout_seconds), layout_wait = _joined(layout_job)
    edges, dissim, zeta = build_graph(image, superpixels, m, centroids, size, features, layout=layout)
    lap("graph", beside=layout_seconds, waited=layout_wait)
    laser_stats, shape_wait = None, 0.0
    if scan_parts is None:  # a scanless frame: no laser segments, no ground plane and no reference labels
        laser, laser_meta = no_laser(m), {"laser": False, "laser_points": 0, "laser_clusters": 0, "laser_groups": 0}
        agree, differ = np.full(m, -1, dtype=np.int64), np.zeros((m, N_CLASSES), dtype=bool)
    else:
        ground, cluster, shape_job = scan_parts
        (shape, shape_seconds), shape_wait = _joined(shape_job)
        scan = LaserScan(ground.plane, ground.points, ground.projection, cluster, shape)
        laser_side = laser_constraints(frame, superpixels, m, settings, scan)
        laser, laser_meta = laser_side.association, {"laser": True, **laser_side.meta()}
        laser_seconds += shape_seconds
    lap("laser", beside=laser_seconds, waited=shape_wait)
    if scan_parts is not None:
        laser_stats = laser_geometry(frame, superpixels, m, settings, laser_side)
        lap("laser_geometry")
        agree = agree_labels(plda, fcn, laser.laser_hit, laser.on_ground)
        differ = differ_sets(fcn, laser.laser_hit, laser.on_ground)
    gt, ground_truth = superpixel_ground_truth(frame, superpixels, m, settings.min_depth)
    lap("references")
    meta = {
        "drive": frame.drive, "index": int(frame.index), "timestamp": float(frame.timestamp),
        "settings_hash": settings.hash, "models_digest": models.digest, "models": models.record,
        "ground_truth": ground_truth, "zeta": float(zeta), **laser_meta, "timings": timings,
    }
    return FrameProblem(unary=unary, edges=edges, dissim=dissim, group=laser.group, laser_hit=laser.laser_hit,
                        on_ground=laser.on_ground, fcn=fcn, plda=plda, agree=agree, differ=differ, gt=gt,
                        size=size, superpixels=superpixels, meta=meta, laser_stats=laser_stats)


_THREADS = {}


def _side_threads() -> ThreadPoolExecutor:
    """This process's threads for the work prepare_frame runs beside the main thread (the laser side's ground,
    clusters and local shape, FCN, texture, graph layout; made anew after a fork, which threads do not survive).
    Three, not one per job: on two cores more threads only contend (docs/results/2026-12-25-realtime-profile-3.md)."""
    if _THREADS.get("pid") != os.getpid():
        _THREADS.update(pid=os.getpid(), pool=ThreadPoolExecutor(3, thread_name_prefix="prepare-frame"))
    return _THREADS["pool"]


def _laser_side(pool, frame, image_shape, settings):
    """(LaserGround, cluster ids, the local shape's job): ground and projection, then the local shape handed to the
    pool and the clusters found here beside it; no side thread ever waits for another."""
    ground = laser_ground(frame, image_shape, settings)
    shape_job = pool.submit(_timed, laser_shape, ground, settings)
    return ground, laser_clusters(ground, settings), shape_job


def _timed(function, *args):
    """(function(*args), the seconds it took)."""
    start = time.perf_counter()
    return function(*args), time.perf_counter() - start


def _joined(job):
    """(a side thread's result, seconds the main thread waited for it); its errors are raised here."""
    start = time.perf_counter()
    return job.result(), time.perf_counter() - start


@dataclass(frozen=True)
class LaserGround:
    """The scan within max_range, its ground plane and which of its points land on the image."""

    plane: GroundPlane
    points: np.ndarray  # the scan within max_range (N×4)
    projection: ImageProjection  # which of `points` land on the image, and where

    def above(self) -> np.ndarray:
        """Positions in `points` of the projected non-ground points, in their order."""
        return self.projection.index[~self.plane.inliers[self.projection.index]]


@dataclass(frozen=True)
class LaserScan(LaserGround):
    """The laser side of one frame before the superpixels: ground plane, projected points and their cluster ids."""

    cluster: np.ndarray  # cluster id per projected point, −1 for ground, noise or small clusters
    shape: np.ndarray  # local_shape of the projected non-ground points, in their order (laser_geometry)


@dataclass(frozen=True)
class LaserConstraints(LaserScan):
    """The laser side of one frame: a LaserScan and its association with the superpixels."""

    association: LaserAssociation

    def meta(self) -> dict:
        """JSON summary for FrameProblem.meta."""
        return {"ground_height": float(self.plane.height), "ground_fitted": bool(self.plane.fitted),
                "laser_points": len(self.projection), "laser_clusters": int(self.cluster.max(initial=-1)) + 1,
                "laser_groups": int(self.association.group.max(initial=-1)) + 1}


def no_laser(m: int) -> LaserAssociation:
    """The association of a scanless frame: no superpixel is hit, on the ground or in a laser segment."""
    return LaserAssociation(np.zeros(m, bool), np.zeros(m, bool), np.full(m, -1, dtype=np.int64), np.zeros(m, np.int64))


def laser_scan(frame, image_shape, settings: PerceptionSettings) -> LaserScan:
    """Ground plane of the whole scan, and Euclidean clusters and local shape of the non-ground points seen by the
    camera (prepare_frame runs them in side threads: the ground, then the clusters beside the local shape)."""
    ground = laser_ground(frame, image_shape, settings)
    return LaserScan(ground.plane, ground.points, ground.projection, laser_clusters(ground, settings),
                     laser_shape(ground, settings))


def laser_ground(frame, image_shape, settings: PerceptionSettings) -> LaserGround:
    """The scan within max_range, its RANSAC ground plane and its projection onto the image.

    RANSAC's products run in one BLAS thread (cqp_env.perception.threads; the same bits as two here), as pLDA's do.
    """
    points = frame.points[np.linalg.norm(frame.points[:, :3], axis=1) <= settings.max_range]
    try:
        with blas_threads(1):
            plane = fit_ground_plane(points, settings.ground_distance, settings.ground_height,
                                     settings.ground_height_tolerance, settings.ground_max_tilt_deg, seed=settings.seed)
    except GroundPlaneError as error:
        if not settings.ground_fallback:
            raise GroundPlaneError(f"frame {frame.drive}#{frame.index}: {error}") from None
        plane = nominal_ground_plane(points, settings.ground_height, settings.ground_distance)
    return LaserGround(plane, points, project_to_image(frame.calib, points, image_shape, settings.min_depth))


def laser_clusters(ground: LaserGround, settings: PerceptionSettings) -> np.ndarray:
    """Cluster id of each projected point: Euclidean clusters of the non-ground ones, −1 for the others."""
    cluster = np.full(len(ground.projection), -1, dtype=np.int64)
    cluster[~ground.plane.inliers[ground.projection.index]] = euclidean_clusters(
        ground.points[ground.above()], settings.cluster_radius, settings.cluster_min_points)
    return cluster


def laser_shape(ground: LaserGround, settings: PerceptionSettings) -> np.ndarray:
    """local_shape of the projected non-ground points, in their order (laser_stats; it needs no superpixels)."""
    return local_shape(ground.points[ground.above(), :3], settings.shape_neighbours, settings.shape_radius)


def laser_geometry(frame, superpixels: np.ndarray, m: int, settings: PerceptionSettings,
                   laser: LaserScan) -> np.ndarray:
    """The frame's FrameProblem.laser_stats: every return of the scan (at any range) counted on its superpixel,
    the sky view below the top ring, and the local geometry of the non-ground points the camera sees."""
    every = project_to_image(frame.calib, frame.points, superpixels.shape, settings.min_depth)
    returns = np.bincount(superpixels[every.row, every.col], minlength=m)
    view = sky_view(pixel_rays(frame.calib, superpixels.shape), superpixels, m, laser.plane.normal, settings.laser_top_deg)
    projected = laser.points[laser.projection.index]
    return superpixel_laser_stats(superpixels, m, laser.projection.row, laser.projection.col, projected,
                                  laser.plane.inliers[laser.projection.index], laser.cluster,
                                  laser.plane.signed_distance(projected), laser.shape, returns, view)


def laser_constraints(frame, superpixels: np.ndarray, m: int, settings: PerceptionSettings,
                      scan: LaserScan | None = None) -> LaserConstraints:
    """The frame's LaserScan (or the one given) and its association with the superpixels."""
    scan = scan or laser_scan(frame, superpixels.shape, settings)
    ground = scan.plane.inliers[scan.projection.index]
    association = associate_superpixels(superpixels, m, scan.projection.row, scan.projection.col, ground,
                                        scan.cluster, settings.segment_min_points, settings.segment_min_share)
    return LaserConstraints(scan.plane, scan.points, scan.projection, scan.cluster, scan.shape, association)
