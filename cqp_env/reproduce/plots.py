"""Figures of both chapters as files: matplotlib on the Agg backend, each figure written as PNG atomically."""
from __future__ import annotations

from pathlib import Path

from cqp_env.core.storage import atomic_open
# matplotlib is imported inside the functions: it is slow to load, and `cqp-env --help` and the tables need none of it


def save_figure(figure, path) -> Path:
    """Write a figure as PNG atomically and close it."""
    import matplotlib.pyplot as plt

    with atomic_open(path) as handle:
        figure.savefig(handle, format="png", dpi=100)
    plt.close(figure)
    return Path(path)


def pyplot():
    """matplotlib.pyplot on the Agg backend: figures are files, never windows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
