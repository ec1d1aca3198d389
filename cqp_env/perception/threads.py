"""One compute thread for perception's numerical libraries: the same numbers whatever the machine's core
count, and no stalls in thread barriers when other jobs load the cores.

On the 2-core machine under load, OpenBLAS's two threads made RANSAC's 10000×3 by 3×50 products 4× slower
in CPU and wall time than one thread, with the same results bit for bit; torch's two threads made the
foreground FCN (~15 ms in one) take 0.6–1.2 s. docs/perception_image.md has the figures.
"""
from __future__ import annotations

from contextlib import contextmanager

from threadpoolctl import ThreadpoolController
# torch is imported inside `torch_threads`: it takes seconds to load and `cqp-env --help` must not pay for it

_BLAS = {}


@contextmanager
def blas_threads(count: int = 1):
    """numpy's BLAS (OpenBLAS/MKL, via threadpoolctl) limited to `count` threads inside the block."""
    if "controller" not in _BLAS:  # found once: listing the loaded libraries takes a few ms

        _BLAS["controller"] = ThreadpoolController()
    with _BLAS["controller"].limit(limits=count, user_api="blas"):
        yield


@contextmanager
def torch_threads(count: int = 1):
    """torch's intra-op thread count set to `count` inside the block and restored after it."""
    import torch

    before = torch.get_num_threads()
    if before != count:
        torch.set_num_threads(count)
    try:
        yield
    finally:
        if before != count:
            torch.set_num_threads(before)
