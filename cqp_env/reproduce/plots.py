"""Figures of both chapters as files: matplotlib on the Agg backend, each figure written as PNG atomically.

matplotlib is imported inside the functions: it is heavy, and `cqp-env --help` and the tables need none of it."""
from __future__ import annotations

from pathlib import Path

from cqp_env.core.storage import atomic_open


def save_figure(figure, path) -> Path:
    """Write a figure as PNG atomically and close it."""
    import matplotlib.pyplot as plt  # noqa: PLC0415

    with atomic_open(path) as handle:
        figure.savefig(handle, format="png", dpi=100)
    plt.close(figure)
    return Path(path)


def pyplot():
    """matplotlib.pyplot on the Agg backend: figures are files, never windows."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    return plt
