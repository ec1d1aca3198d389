"""Figures of both chapters as files: matplotlib on the Agg backend, the report's conventions
(cqp_env/runs/plot_style.py), the legend right of the plots and a title over them, each figure written as PNG
atomically."""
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


def finish(figure, legend_axes, title: str, path, legend_size: int = 8) -> Path:
    """The legend right of `legend_axes`, `title` over the whole figure, then the PNG (save_figure)."""
    legend_axes.legend(fontsize=legend_size, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    return save_figure(figure, path)


def pyplot():
    """matplotlib.pyplot on the Agg backend: figures are files, never windows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
