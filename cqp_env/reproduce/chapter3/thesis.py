"""The thesis's numbers for Chapter 3 (§3.4, KITTI validation images of drives 0093, 0095, 0021, 0059, 0043),
as printed in Tables 3.2 and 3.3, to stand beside ours."""

# Table 3.2: mean ± the thesis's spread for macro precision, recall, per-class binary accuracy and its "F1 Score",
# which is 2·P̄·R̄/(P̄ + R̄) of the row's macro precision and recall (`f1_thesis`), not the mean of per-class F1s.
# The extracted text interleaves some rows' ± values with the next row; where a value is ambiguous it is None.
TABLE_3_2 = {
    "unary": {"precision": (0.7027, 0.045), "recall": (0.5127, 0.061), "accuracy": (0.8826, 0.045),
              "f1_thesis": (0.5927, 0.057)},
    "icm": {"precision": (0.7671, 0.032), "recall": (0.8023, 0.048), "accuracy": (0.9185, 0.044),
            "f1_thesis": (0.7843, 0.061)},
    "mcmc": {"precision": (0.7629, 0.032), "recall": (0.7999, 0.041), "accuracy": (0.9116, 0.024),
             "f1_thesis": (0.7810, 0.062)},
    "lbp": {"precision": (0.7435, 0.051), "recall": (0.7197, 0.081), "accuracy": (0.9024, 0.053),
            "f1_thesis": (0.7314, 0.067)},
    "qp": {"precision": (0.8001, 0.032), "recall": (0.7645, 0.048), "accuracy": (0.9150, 0.053),
           "f1_thesis": (0.7818, 0.040)},
    "hop": {"precision": (0.8319, 0.072), "recall": (0.8143, 0.067), "accuracy": (0.9278, 0.022),
            "f1_thesis": (0.8230, 0.070)},
    "cqp": {"precision": (0.8549, 0.079), "recall": (0.8424, 0.078), "accuracy": (0.9507, 0.025),
            "f1_thesis": (0.8482, 0.076)},
}



def thesis_entries(method: str) -> dict:
    """A table row's `thesis` (Table 3.2's printed means; its F1 as `f1_thesis`) and `thesis_spread` entries."""
    return {"thesis": {k: v[0] for k, v in TABLE_3_2[method].items()},
            "thesis_spread": {k: v[1] for k, v in TABLE_3_2[method].items()}}


# Table 3.3: per class, HOP and CQP (no spreads printed).
TABLE_3_3 = {
    "pedestrian_cyclist": {"hop": (0.7689, 0.5134, 0.9670, 0.6153), "cqp": (0.7700, 0.5334, 0.9772, 0.6302)},
    "ground": {"hop": (0.8431, 0.9747, 0.9569, 0.9032), "cqp": (0.8554, 0.9775, 0.9789, 0.9124)},
    "vegetation": {"hop": (0.8284, 0.5161, 0.9468, 0.5931), "cqp": (0.8440, 0.5359, 0.9473, 0.6192)},
    "building": {"hop": (0.8431, 0.8448, 0.8652, 0.8382), "cqp": (0.8420, 0.8838, 0.9103, 0.8568)},
    "sky": {"hop": (0.7519, 0.7690, 0.9723, 0.7265), "cqp": (0.7877, 0.7564, 0.9780, 0.7461)},
    "vehicle": {"hop": (0.8485, 0.7101, 0.9031, 0.7614), "cqp": (0.9089, 0.8058, 0.9413, 0.8543)},
}
TABLE_3_3_ORDER = ("precision", "recall", "accuracy", "f1")

METHOD_NAMES = {"unary": "pLDA unary (argmax)", "icm": "ICM", "mcmc": "MCMC (Gibbs)", "lbp": "LBP",
                "qp": "QP relaxation", "hop": "HOP (robust Pⁿ)", "cqp": "CQP", "map": "MAP (α-expansion, hard groups)"}
