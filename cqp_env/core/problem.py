"""`FrameProblem`: one frame's CRF (unaries, graph, laser groups, reference labels), saved as pickle-free `.npz`,
and `Solution`, a labelling of it.

Everything the learning loop needs and nothing image-sized but the optional superpixel map. Every
field is validated on construction and on load; an error names the field and what is wrong. Both live
below perception (which builds problems), the crf (which solves them) and the env (which streams them).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from cqp_env.core.classes import N_CLASSES
from cqp_env.core.storage import load_npz, save_npz

FORMAT_VERSION = 1
# columns of FrameProblem.laser_stats (cqp_env.perception.laser_geometry): all returns on the superpixel at any
# range; 1 where the laser looks and no return means sky; its non-ground points: number, mean and top height
# above the ground plane (m), mean local linearity, planarity, scatter and verticality; the extent of the laser
# cluster holding most of them: length, width (m) and top above the ground (m)
LASER_STATS = ("returns", "sky_view", "nonground", "height", "top", "linearity", "planarity", "scatter",
               "verticality", "cluster_length", "cluster_width", "cluster_top")


OPTIONAL = ("superpixels", "laser_stats")  # fields a saved problem may leave out


class ProblemError(ValueError):
    """A FrameProblem field is malformed; the message names the field (and the file when loading)."""


@dataclass(eq=False)
class FrameProblem:
    """The CRF of one frame over m superpixels and 7 labels.

    unary     m×7 float ≥ 0   fused unary potentials ψ_i(y_i^p) (Eq. 4.1)
    edges     E×2 int, i < j  superpixel adjacency (Eq. 3.2), no duplicates
    dissim    E float in [0,1] dis(i, j) of Eq. 3.3
    group     m int           laser segment id 0..G-1 (no gaps), −1 = unconstrained
    laser_hit m bool          v_k: some laser point projects onto the superpixel
    on_ground m bool          the superpixel's points lie on the RANSAC ground plane
    fcn       m int           foreground class the FCN saw (0 pedestrian or 5 vehicle), −1 = none
    plda      m×7 float       pLDA posteriors φ (rows sum to 1)
    agree     m int           reference label of S_agree (Eq. 4.6), −1 = none
    differ    m×7 bool        differ[k, p]: k ∈ S_p of S_differ (Eq. 4.7), "not class p"
    gt        m int           majority ground-truth class, −1 = unknown
    size      m int > 0       superpixel area in pixels (for pixel-weighted metrics)
    superpixels H×W int32 or None  superpixel id per pixel
    meta      dict of JSON values  provenance (source, drive, frame index, settings hash)
    laser_stats m×len(LASER_STATS) float or None  per-superpixel laser geometry, NaN = undefined (no such
              points); None for problems prepared before pipeline version 3, random problems and scanless frames
    """

    unary: np.ndarray
    edges: np.ndarray
    dissim: np.ndarray
    group: np.ndarray
    laser_hit: np.ndarray
    on_ground: np.ndarray
    fcn: np.ndarray
    plda: np.ndarray
    agree: np.ndarray
    differ: np.ndarray
    gt: np.ndarray
    size: np.ndarray
    superpixels: np.ndarray | None = None
    meta: dict = field(default_factory=dict)
    laser_stats: np.ndarray | None = None

    def __post_init__(self):
        self._coerce()
        self.validate()

    @property
    def m(self) -> int:
        """Number of superpixels (CRF nodes)."""
        return len(self.unary)

    @property
    def n_groups(self) -> int:
        """Number of laser constraint groups."""
        return int(self.group.max()) + 1 if len(self.group) and self.group.max() >= 0 else 0

    def _coerce(self):
        floats = ("unary", "dissim", "plda")
        ints = ("edges", "group", "fcn", "agree", "gt", "size")
        bools = ("laser_hit", "on_ground", "differ")
        for name in floats + ints + bools:
            value = np.asarray(getattr(self, name))
            if name in floats:
                if not (np.issubdtype(value.dtype, np.floating) or np.issubdtype(value.dtype, np.integer)):
                    raise ProblemError(f"{name}: expected numbers, got dtype {value.dtype}")
                value = value.astype(np.float64)
            elif name in ints:
                if value.size and not np.issubdtype(value.dtype, np.integer):
                    if np.issubdtype(value.dtype, np.floating) and np.all(np.isfinite(value)) and np.all(value == np.round(value)):
                        value = value.astype(np.int64)
                    else:
                        raise ProblemError(f"{name}: expected integers, got dtype {value.dtype}")
                value = value.astype(np.int64)
            else:
                if value.size and value.dtype != np.bool_:
                    if not np.all(np.isin(value, (0, 1))):
                        raise ProblemError(f"{name}: expected booleans (0/1), got values {np.unique(value)[:5]}")
                value = value.astype(bool)
            setattr(self, name, value)
        if self.edges.size == 0:
            self.edges = self.edges.reshape(0, 2)
        if self.superpixels is not None:
            self.superpixels = np.asarray(self.superpixels)
        if self.laser_stats is not None:
            self.laser_stats = np.asarray(self.laser_stats, dtype=np.float64)
        if not isinstance(self.meta, dict):
            raise ProblemError(f"meta: expected a dict, got {type(self.meta).__name__}")

    def validate(self):
        """Raise ProblemError naming the first malformed field."""
        m = self.unary.shape[0] if self.unary.ndim == 2 else -1
        _check(self.unary.ndim == 2 and self.unary.shape[1] == N_CLASSES, "unary", f"shape must be (m, {N_CLASSES}), got {self.unary.shape}")
        _check(m > 0, "unary", "must have at least one superpixel")
        for name in ("unary", "dissim", "plda"):
            value = getattr(self, name)
            _check(np.all(np.isfinite(value)), name, f"contains NaN or inf at {np.argwhere(~np.isfinite(value))[:3].tolist()}")
        _check(np.all(self.unary >= 0), "unary", f"must be ≥ 0, min is {self.unary.min():g}")
        for name, shape in (("plda", (m, N_CLASSES)), ("differ", (m, N_CLASSES))):
            _check(getattr(self, name).shape == shape, name, f"shape must be {shape}, got {getattr(self, name).shape}")
        for name in ("group", "laser_hit", "on_ground", "fcn", "agree", "gt", "size"):
            _check(getattr(self, name).shape == (m,), name, f"shape must be ({m},), got {getattr(self, name).shape}")
        _check(np.all(self.plda >= 0), "plda", f"must be ≥ 0, min is {self.plda.min():g}")
        _check(np.allclose(self.plda.sum(1), 1, atol=1e-4), "plda", "rows must sum to 1")

        edges = self.edges
        _check(edges.ndim == 2 and edges.shape[1] == 2, "edges", f"shape must be (E, 2), got {edges.shape}")
        _check(self.dissim.shape == (len(edges),), "dissim", f"shape must be ({len(edges)},), got {self.dissim.shape}")
        if len(edges):
            _check(edges.min() >= 0 and edges.max() < m, "edges", f"node ids must lie in 0..{m - 1}, got {edges.min()}..{edges.max()}")
            _check(np.all(edges[:, 0] < edges[:, 1]), "edges", f"each edge must have i < j, row {int(np.argmax(edges[:, 0] >= edges[:, 1]))} does not")
            _check(len(np.unique(edges[:, 0] * m + edges[:, 1])) == len(edges), "edges", "contains duplicate edges")
            _check(self.dissim.min() >= 0 and self.dissim.max() <= 1, "dissim", f"must lie in [0, 1], got {self.dissim.min():g}..{self.dissim.max():g}")

        group = self.group
        _check(group.min() >= -1, "group", f"ids must be ≥ −1, got {group.min()}")
        used = np.unique(group[group >= 0])
        _check(np.array_equal(used, np.arange(len(used))), "group", f"ids must be 0..G-1 without gaps, got {used[:10].tolist()}")
        for name in ("agree", "gt"):
            value = getattr(self, name)
            _check(value.min() >= -1 and value.max() < N_CLASSES, name, f"labels must lie in −1..{N_CLASSES - 1}, got {value.min()}..{value.max()}")
        _check(np.all(np.isin(self.fcn, (-1, 0, 5))), "fcn", f"must be −1, 0 or 5, got {np.unique(self.fcn)[:10].tolist()}")
        _check(self.size.min() > 0, "size", f"must be > 0, min is {self.size.min()}")
        if self.superpixels is not None:
            sp = self.superpixels
            _check(sp.ndim == 2 and np.issubdtype(sp.dtype, np.integer), "superpixels", f"must be an H×W integer map, got {sp.shape} {sp.dtype}")
            _check(sp.min() >= 0 and sp.max() == m - 1, "superpixels", f"ids must cover 0..{m - 1}, got {sp.min()}..{sp.max()}")
        if self.laser_stats is not None:
            stats = self.laser_stats
            _check(stats.shape == (m, len(LASER_STATS)), "laser_stats", f"shape must be ({m}, {len(LASER_STATS)}), got {stats.shape}")
            _check(not np.isinf(stats).any(), "laser_stats", "contains inf (undefined entries are NaN)")

    # ------------------------------------------------------------------ persistence
    def save(self, path) -> Path:
        """Write the problem as a pickle-free `.npz`, atomically (temp file + rename)."""
        path = Path(path)
        arrays = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in OPTIONAL + ("meta",)}
        if self.superpixels is not None:
            arrays["superpixels"] = self.superpixels.astype(np.int32)
        if self.laser_stats is not None:
            arrays["laser_stats"] = self.laser_stats
        arrays["meta_json"] = np.array(json.dumps(self.meta, sort_keys=True))
        arrays["format_version"] = np.array(FORMAT_VERSION)
        save_npz(path, arrays)
        return path

    @classmethod
    def load(cls, path) -> "FrameProblem":
        """Read and validate a problem written by `save`; errors name the file and the field."""
        path = Path(path)
        contents = load_npz(path, "FrameProblem", format_version=FORMAT_VERSION, error=ProblemError)
        contents.pop("format_version")
        kwargs = {}
        for f in fields(cls):
            if f.name == "meta":
                kwargs["meta"] = json.loads(str(contents.pop("meta_json", "{}")))
            elif f.name in contents:
                kwargs[f.name] = contents.pop(f.name)
            elif f.name not in OPTIONAL:
                raise ProblemError(f"{path}: field '{f.name}' is missing")
        if contents:
            raise ProblemError(f"{path}: unknown fields {sorted(contents)}")
        try:
            return cls(**kwargs)
        except ProblemError as error:
            raise ProblemError(f"{path}: {error}") from None


@dataclass
class Solution:
    """A labelling of the m superpixels with its soft assignment μ (m×7), objective (Eq. 4.4a) and iteration count."""

    labels: np.ndarray
    mu: np.ndarray
    objective: float
    iterations: int
    converged: bool = True


def _check(condition, name, message):
    if not condition:
        raise ProblemError(f"{name}: {message}")
