"""The camera's response to exposed radiance in one compiled pass over the pixels (numba): tone curve, read and shot
noise and quantisation to uint8, the float32 operations of the numpy form in `shading.develop` in its order
(tests/test_synthetic_kernels.py holds it to it)."""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def sensor_response(image, gain, tone, sigma, noise, steps_per_unit):
    """uint8 H×W×3 of radiance `image` times `gain` (both H×W×3): its step of the lookup tables `tone` and `sigma`
    (steps_per_unit steps a unit), the tone plus sigma times the unit `noise`, times 255, rounded and clipped."""
    h, w, c = image.shape
    out = np.empty((h, w, c), np.uint8)
    last = np.float32(len(tone) - 1)
    zero, full, half = np.float32(0), np.float32(255), np.float32(0.5)
    for y in range(h):
        for x in range(w):
            for k in range(c):
                step = image[y, x, k] * gain[y, x, k] * steps_per_unit
                step = zero if step < zero else step      # np.clip's order: NaN and -0.0 pass
                step = last if step > last else step
                index = np.int32(step)
                value = (tone[index] + sigma[index] * noise[y, x, k]) * full + half
                value = zero if value < zero else value
                value = full if value > full else value
                out[y, x, k] = np.uint8(value)
    return out
