"""One thread for torch, BLAS and OpenMP in a worker: the pool or cluster is the parallelism, and the same thread count
everywhere keeps floating-point sums, hence results, identical on every backend and node."""
from __future__ import annotations

import contextlib
import warnings

from threadpoolctl import threadpool_limits

from cqp_env.online.scenario_frames import StandInWarning
# torch is imported inside `one_thread`: it takes seconds to load and `cqp-env --help` must not pay for it


@contextlib.contextmanager
def one_thread():
    """Run the block on one thread, stand-in warnings silenced (the driver has told the user)."""
    import torch

    torch.set_num_threads(1)
    with threadpool_limits(limits=1), warnings.catch_warnings():
        warnings.simplefilter("ignore", StandInWarning)
        yield
