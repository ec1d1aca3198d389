"""pLDA (§2.1.1, §3.3.5): shrinkage linear discriminant analysis giving the unary posteriors φ (m×7).

Fitting uses scikit-learn's LinearDiscriminantAnalysis; the fitted model is its linear decision
function (coefficients, intercepts) plus class means and priors, saved as a pickle-free `.npz`, and
posteriors are its softmax. Classes absent from training get probability ABSENT_PROBABILITY.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from cqp_env.core.classes import N_CLASSES
from cqp_env.core.storage import load_npz, save_npz
# scikit-learn is imported inside `fit`: it is slow to load and a loaded model predicts with numpy alone

ABSENT_PROBABILITY = 1e-6
SOLVERS = ("lsqr", "eigen", "svd")
FORMAT_VERSION = 1
PRETRAINED_PATH = Path(__file__).parent / "models" / "plda.npz"


class PLDA:
    """Linear discriminant classifier over the 7 classes with Ledoit–Wolf shrinkage by default.

    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = np.vstack([rng.normal(0, 1, (50, 4)), rng.normal(3, 1, (50, 4))]); y = np.repeat([1, 4], 50)
    >>> PLDA().fit(X, y).predict_proba(X).shape
    (100, 7)
    """

    def __init__(self, solver="lsqr", shrinkage="auto"):
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        if solver == "svd" and shrinkage is not None:
            raise ValueError(f"shrinkage needs solver 'lsqr' or 'eigen', got solver 'svd' with shrinkage {shrinkage!r}")
        if shrinkage is not None and shrinkage != "auto" and not (0.0 <= float(shrinkage) <= 1.0):
            raise ValueError(f"shrinkage must be None, 'auto' or a float in [0, 1], got {shrinkage!r}")
        self.solver = solver
        self.shrinkage = shrinkage
        self.coef_ = self.intercept_ = self.classes_ = self.means_ = self.priors_ = None

    def fit(self, X, y):
        """Fit on features X (n×d) and class ids y (n,) in 0..6; needs at least two classes."""
        from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

        X = np.asarray(X, dtype=np.float64)
        y = np.asarray(y)
        if X.ndim != 2 or len(X) != len(y):
            raise ValueError(f"X must be n×d with one label per row, got X {X.shape} and y {y.shape}")
        if len(y) and (y.min() < 0 or y.max() >= N_CLASSES):
            raise ValueError(f"y must hold class ids 0..{N_CLASSES - 1}, got {np.unique(y)[:10].tolist()}")
        classes = np.unique(y)
        if len(classes) < 2:
            raise ValueError(f"y must contain at least two classes, got {classes.tolist()}")
        lda = LinearDiscriminantAnalysis(solver=self.solver, shrinkage=self.shrinkage).fit(X, y)
        coef, intercept = lda.coef_, lda.intercept_
        if len(classes) == 2:  # sklearn keeps one row: p(class 1) = sigmoid(d) = softmax([0, d])
            coef = np.vstack([np.zeros_like(coef), coef])
            intercept = np.concatenate([[0.0], intercept])
        self.coef_, self.intercept_ = coef, intercept
        self.classes_, self.means_, self.priors_ = lda.classes_.astype(np.int64), lda.means_, lda.priors_
        return self

    def _check_fitted(self):
        if self.coef_ is None:
            raise RuntimeError("PLDA is not fitted: call fit() or PLDA.load() first")

    def decision_function(self, X):
        """Linear discriminant scores of the trained classes (n × len(classes_))."""
        self._check_fitted()
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.coef_.shape[1]:
            raise ValueError(f"X must be n×{self.coef_.shape[1]}, got {X.shape}")
        return X @ self.coef_.T + self.intercept_

    def predict_proba(self, X):
        """Posteriors φ over all 7 classes (n×7, rows sum to 1); absent classes get a tiny probability."""
        scores = self.decision_function(X)
        scores -= scores.max(axis=1, keepdims=True)
        present = np.exp(scores)
        present /= present.sum(axis=1, keepdims=True)
        proba = np.full((len(scores), N_CLASSES), ABSENT_PROBABILITY)
        proba[:, self.classes_] = present
        return proba / proba.sum(axis=1, keepdims=True)

    def predict(self, X):
        """Most probable class id per row."""
        return self.predict_proba(X).argmax(axis=1)

    def save(self, path) -> Path:
        """Write the fitted model as a pickle-free `.npz`, atomically."""
        self._check_fitted()
        return save_npz(path, dict(coef=self.coef_, intercept=self.intercept_, classes=self.classes_, means=self.means_,
                                   priors=self.priors_, solver=np.array(self.solver), shrinkage=np.array(str(self.shrinkage)),
                                   format_version=np.array(FORMAT_VERSION)))

    @classmethod
    def pretrained(cls) -> "PLDA":
        """The model shipped with the package (cqp_env/perception/models/plda.npz), made by `cqp-env train`."""
        if not PRETRAINED_PATH.is_file():
            raise FileNotFoundError(f"{PRETRAINED_PATH}: no shipped pLDA model; run `cqp-env train` to make one")
        return cls.load(PRETRAINED_PATH)

    @classmethod
    def load(cls, path) -> "PLDA":
        """Read a model written by `save`; errors name the file and the field."""
        contents = load_npz(path, "pLDA model", ("coef", "intercept", "classes", "means", "priors", "solver", "shrinkage"),
                            FORMAT_VERSION)
        coef, intercept, classes = contents["coef"], contents["intercept"], contents["classes"].astype(np.int64)
        if coef.ndim != 2 or intercept.shape != (len(coef),) or classes.shape != (len(coef),):
            raise ValueError(f"{path}: coef {coef.shape}, intercept {intercept.shape} and classes {classes.shape} disagree")
        if classes.min() < 0 or classes.max() >= N_CLASSES or len(np.unique(classes)) != len(classes):
            raise ValueError(f"{path}: classes must be distinct ids in 0..{N_CLASSES - 1}, got {classes.tolist()}")
        if not (np.all(np.isfinite(coef)) and np.all(np.isfinite(intercept))):
            raise ValueError(f"{path}: coef/intercept contain NaN or inf")
        shrinkage = str(contents["shrinkage"])
        model = cls.__new__(cls)
        model.solver = str(contents["solver"])
        model.shrinkage = None if shrinkage == "None" else shrinkage if shrinkage == "auto" else float(shrinkage)
        model.coef_, model.intercept_, model.classes_ = coef, intercept, classes
        model.means_, model.priors_ = contents["means"], contents["priors"]
        return model
