"""`random_problem(m, seed, **knobs)`: a FrameProblem with planted ground truth, for tests, benchmarks and drift.

Superpixels are a jittered grid in a 1242×375 image rectangle joined to their ~10 nearest neighbours
(Eq. 3.2). The planted truth is a Voronoi partition into regions, each with one class drawn by image
height (sky above, ground below). The simulated sensors err at set rates: pLDA posteriors are noisy
softmaxes of the truth with class confusion and a per-class logit bias, the FCN sees pedestrians and
vehicles, the laser misses some superpixels and the RANSAC ground plane is sometimes wrong. Laser
segments tile the regions (ground removed first, as in §3.3.4), and a share of them is merged across a
region boundary (impure). Reference labels follow Eq. 4.6/4.7 from the sensor fields.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from cqp_env.core.classes import GROUND, N_CLASSES, PEDESTRIAN, SKY, UNKNOWN, VEHICLE
from cqp_env.core.problem import FrameProblem

IMAGE_WIDTH, IMAGE_HEIGHT = 1242, 375
# class weights of a region by the height band of its seed: top, middle and bottom third of the image
BAND_PRIOR = np.array([
    # ped   ground veg   build  sky   veh   unknown
    [0.00, 0.00, 0.20, 0.25, 0.55, 0.00, 0.00],
    [0.06, 0.05, 0.30, 0.35, 0.02, 0.17, 0.05],
    [0.04, 0.80, 0.04, 0.02, 0.00, 0.09, 0.01],
])
SHARES = ("confusion", "coverage", "purity", "laser_miss", "ground_error", "fcn_recall", "fcn_false",
          "reference_share", "reference_correct")


def random_problem(m: int = 1600, seed: int = 0, *, regions: int | None = None, neighbours: float = 10.0,
                   class_mix=None, strength: float = 2.0, noise: float = 1.0, confusion: float = 0.1,
                   bias=None, contrast: float = 0.5, dissim_noise: float = 0.1, coverage: float = 0.8,
                   segment_size: float = 60.0, purity: float = 0.9, group_ground: bool = False,
                   laser_miss: float = 0.05, ground_error: float = 0.05, fcn_recall: float = 0.8,
                   fcn_false: float = 0.01, reference_share: float = 0.3,
                   reference_correct: float = 0.93) -> FrameProblem:
    """A seeded random FrameProblem of m superpixels; every knob is documented in docs/crf_core.md."""
    knobs = dict(m=m, seed=seed, regions=regions, neighbours=neighbours, strength=strength, noise=noise,
                 confusion=confusion, contrast=contrast, dissim_noise=dissim_noise, coverage=coverage,
                 segment_size=segment_size, purity=purity, group_ground=group_ground, laser_miss=laser_miss,
                 ground_error=ground_error, fcn_recall=fcn_recall, fcn_false=fcn_false,
                 reference_share=reference_share, reference_correct=reference_correct)
    class_mix = _vector("class_mix", class_mix, 1.0, nonnegative=True)
    bias = _vector("bias", bias, 0.0, nonnegative=False)
    _check_knobs(knobs, class_mix)
    rng = np.random.default_rng(seed)

    xy = _positions(m, rng)
    cell_area = IMAGE_WIDTH * IMAGE_HEIGHT / m
    edges = _edges(xy, neighbours)
    region, gt = _regions(xy, regions or max(2, m // 40), class_mix, rng)
    plda = _plda(gt, strength, noise, confusion, bias, rng)
    laser_hit, on_ground, fcn = _sensors(gt, laser_miss, ground_error, fcn_recall, fcn_false, rng)
    agree = _agree(gt, reference_share, reference_correct, rng)
    _make_consistent(agree, laser_hit, on_ground, fcn)
    differ = np.zeros((m, N_CLASSES), dtype=bool)  # Eq. 4.7c–f
    differ[:, PEDESTRIAN] = fcn != PEDESTRIAN
    differ[:, GROUND] = laser_hit & ~on_ground
    differ[:, SKY] = laser_hit
    differ[:, VEHICLE] = fcn != VEHICLE
    eligible = laser_hit & (group_ground | ~on_ground) & (rng.random(m) < coverage)
    group = _laser_segments(xy, region, gt, edges, eligible, segment_size * cell_area, purity, rng)

    boundary = np.where(gt[edges[:, 0]] != gt[edges[:, 1]], contrast,
                        np.where(region[edges[:, 0]] != region[edges[:, 1]], 0.5 * contrast, 0.0))
    dissim = np.clip(0.1 + boundary + dissim_noise * rng.standard_normal(len(edges)), 0.0, 1.0)
    unary = plda.copy()  # Eq. 4.1: average pLDA with the FCN's vote where the FCN saw a foreground class
    seen = fcn >= 0
    unary[seen] *= 0.5
    unary[np.flatnonzero(seen), fcn[seen]] += 0.5
    size = np.maximum(1, np.round(cell_area * rng.uniform(0.5, 1.5, m))).astype(np.int64)
    meta = {"source": "random_problem", **knobs, "class_mix": class_mix.tolist(), "bias": bias.tolist()}
    return FrameProblem(unary=unary, edges=edges, dissim=dissim, group=group, laser_hit=laser_hit,
                        on_ground=on_ground, fcn=fcn, plda=plda, agree=agree, differ=differ, gt=gt,
                        size=size, meta=meta)


def _vector(name, value, default, nonnegative):
    if value is None:
        return np.full(N_CLASSES, float(default))
    value = np.asarray(value, dtype=np.float64)
    if value.shape != (N_CLASSES,) or not np.all(np.isfinite(value)) or (nonnegative and np.any(value < 0)):
        kind = "non-negative " if nonnegative else ""
        raise ValueError(f"{name} must be {N_CLASSES} finite {kind}numbers, got {value.tolist()}")
    return value


def _check_knobs(knobs, class_mix):
    if int(knobs["m"]) != knobs["m"] or knobs["m"] < 1:
        raise ValueError(f"m must be an integer ≥ 1, got {knobs['m']!r}")
    for name in SHARES:
        if not 0.0 <= knobs[name] <= 1.0:
            raise ValueError(f"{name} must lie in [0, 1], got {knobs[name]!r}")
    for name in ("neighbours", "segment_size", "strength", "noise", "contrast", "dissim_noise"):
        if not (np.isfinite(knobs[name]) and knobs[name] >= 0):
            raise ValueError(f"{name} must be a finite number ≥ 0, got {knobs[name]!r}")
    if knobs["regions"] is not None and (int(knobs["regions"]) != knobs["regions"] or knobs["regions"] < 1):
        raise ValueError(f"regions must be an integer ≥ 1, got {knobs['regions']!r}")
    if np.all((BAND_PRIOR * class_mix).sum(axis=1) <= 0):
        raise ValueError(f"class_mix leaves no class to draw: {class_mix.tolist()}")


def _positions(m, rng):
    """Superpixel centroids: m cells of a near-square grid over the image, jittered within their cells."""
    cols = max(1, int(round(np.sqrt(m * IMAGE_WIDTH / IMAGE_HEIGHT))))
    rows = int(np.ceil(m / cols))
    cells = np.sort(rng.choice(rows * cols, size=m, replace=False))
    cw, ch = IMAGE_WIDTH / cols, IMAGE_HEIGHT / rows
    jitter = rng.uniform(-0.35, 0.35, (m, 2))
    return np.column_stack([(cells % cols + 0.5 + jitter[:, 0]) * cw, (cells // cols + 0.5 + jitter[:, 1]) * ch])


def _edges(xy, neighbours):
    """Eq. 3.2: all pairs closer than ζ, ζ the median distance to the k-th nearest neighbour; sorted (i < j) rows."""
    k = int(min(round(neighbours), len(xy) - 1))
    if k < 1:
        return np.zeros((0, 2), dtype=np.int64)
    tree = cKDTree(xy)
    radius = float(np.median(tree.query(xy, k=k + 1)[0][:, -1]))
    pairs = tree.query_pairs(radius, output_type="ndarray").astype(np.int64).reshape(-1, 2)
    pairs = np.sort(pairs, axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def _regions(xy, n_regions, class_mix, rng):
    """Voronoi regions of random seeds; each region's class is drawn by the height band of its seed."""
    seeds = rng.uniform((0, 0), (IMAGE_WIDTH, IMAGE_HEIGHT), (n_regions, 2))
    region = cKDTree(seeds).query(xy)[1]
    weights = BAND_PRIOR * class_mix
    weights[weights.sum(axis=1) <= 0] = class_mix  # a band emptied by class_mix draws from the mix itself
    band = np.minimum(2, (3 * seeds[:, 1] / IMAGE_HEIGHT).astype(int))
    cumulative = np.cumsum(weights / weights.sum(axis=1, keepdims=True), axis=1)[band]
    region_class = np.minimum(N_CLASSES - 1, (rng.random((n_regions, 1)) > cumulative).sum(axis=1))
    return region, region_class[region].astype(np.int64)


def _plda(gt, strength, noise, confusion, bias, rng):
    """Noisy posteriors: softmax of strength·onehot(seen class) + noise + per-class bias."""
    m = len(gt)
    seen = gt.copy()
    confused = rng.random(m) < confusion
    seen[confused] = (gt[confused] + rng.integers(1, N_CLASSES, confused.sum())) % N_CLASSES
    logits = strength * np.eye(N_CLASSES)[seen] + noise * rng.standard_normal((m, N_CLASSES)) + bias
    logits -= logits.max(axis=1, keepdims=True)
    posterior = np.exp(logits)
    return posterior / posterior.sum(axis=1, keepdims=True)


def _sensors(gt, laser_miss, ground_error, fcn_recall, fcn_false, rng):
    """v_k (no laser on sky), the RANSAC ground flag with errors, and the FCN's foreground votes."""
    m = len(gt)
    laser_hit = (gt != SKY) & (rng.random(m) >= laser_miss)
    on_ground = laser_hit & ((gt == GROUND) ^ (rng.random(m) < ground_error))
    foreground = (gt == PEDESTRIAN) | (gt == VEHICLE)
    fcn = np.where(foreground & (rng.random(m) < fcn_recall), gt, -1)
    false_vote = ~foreground & (rng.random(m) < fcn_false)
    fcn[false_vote] = rng.choice((PEDESTRIAN, VEHICLE), false_vote.sum())
    return laser_hit, on_ground, fcn.astype(np.int64)


def _agree(gt, share, correct, rng):
    """S_agree references on a share of the superpixels of classes 0..5, right with probability `correct`."""
    m = len(gt)
    eligible = np.flatnonzero(gt != UNKNOWN)
    chosen = rng.choice(eligible, size=min(len(eligible), int(round(share * m))), replace=False)
    agree = np.full(m, -1, dtype=np.int64)
    wrong = rng.random(len(chosen)) >= correct
    # a wrong reference is another of the six reference classes
    other = (gt[chosen] + rng.integers(1, UNKNOWN, len(chosen))) % UNKNOWN
    agree[chosen] = np.where(wrong, other, gt[chosen])
    return agree


def _make_consistent(agree, laser_hit, on_ground, fcn):
    """Set the sensor flags that Eq. 4.6c–h require of each reference (in place)."""
    objects = (agree == PEDESTRIAN) | (agree == VEHICLE) | (agree == 3)
    laser_hit[objects | (agree == GROUND)] = True
    on_ground[objects | (agree == SKY)] = False
    on_ground[agree == GROUND] = True
    fcn[objects] = np.where(agree[objects] == 3, -1, agree[objects])
    laser_hit[agree == SKY] = False
    fcn[agree == SKY] = -1


def _laser_segments(xy, region, gt, edges, eligible, segment_area, purity, rng):
    """Laser segments: eligible superpixels tiled by (region, grid cell); 1 − purity of them merged across a boundary."""
    m = len(region)
    side = np.sqrt(segment_area)
    offset = rng.uniform(0, side, 2)
    cell = np.floor((xy + offset) / side).astype(np.int64)
    key = (region * (cell[:, 0].max() + 1) + cell[:, 0]) * (cell[:, 1].max() + 1) + cell[:, 1]
    segment = np.full(m, -1, dtype=np.int64)
    segment[eligible] = np.unique(key[eligible], return_inverse=True)[1]
    n_segments = int(segment.max()) + 1
    if n_segments == 0:
        return segment
    # under-segmentation: an impure segment absorbs a touching segment of another class
    impure = rng.random(n_segments) >= purity
    a, b = segment[edges[:, 0]], segment[edges[:, 1]]
    crossing = (a >= 0) & (b >= 0) & (gt[edges[:, 0]] != gt[edges[:, 1]])
    a, b = np.concatenate([a[crossing], b[crossing]]), np.concatenate([b[crossing], a[crossing]])
    keep = impure[a]
    a, b = a[keep], b[keep]
    first = np.unique(a, return_index=True)[1]
    merges = coo_matrix((np.ones(len(first)), (a[first], b[first])), shape=(n_segments, n_segments))
    merged = connected_components(merges, directed=False)[1]
    group = np.full(m, -1, dtype=np.int64)
    group[eligible] = merged[segment[eligible]]
    # a segment of one superpixel constrains nothing (the thesis drops small clusters)
    counts = np.bincount(group[eligible], minlength=n_segments)
    group[eligible & (counts[np.maximum(group, 0)] < 2)] = -1
    used = group >= 0
    group[used] = np.unique(group[used], return_inverse=True)[1]
    return group
