"""Each pair of a k-nearest-neighbour list counted once (numba), for graph.neighbour_threshold's ζ.

A pair listed from both of its ends (i among j's neighbours and j among i's) is kept where its lower end lists
it, as np.unique's first index over the source-major list kept it; the key sort it replaces took a third of ζ.
"""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def first_listed(index):
    """m×k bool of a query's neighbour ids (`index`, self left out): each entry that is the first listing of its
    unordered pair in source-major order."""
    m, k = index.shape
    first = np.empty((m, k), np.bool_)
    for source in range(m):
        for a in range(k):
            target = index[source, a]
            first[source, a] = True
            for b in range(k if target < source else 0):  # listed before from the lower end?
                if index[target, b] == source:
                    first[source, a] = False
                    break
            for b in range(a):  # or earlier in the same list
                if index[source, b] == target:
                    first[source, a] = False
                    break
    return first
