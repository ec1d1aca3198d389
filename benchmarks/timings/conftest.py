"""The timing suite (`make timings`): pytest-benchmark measures every figure, and each one's record carries the
machine's CPU count and its load average before and after (extra_info), so a figure is never read without the
load it was measured under. Where load would decide a time, the figure is also given as a ratio to a reference
timed alternately in the same rounds (`reference`)."""
import os
import time

import numpy as np
import pytest


@pytest.fixture
def timed(benchmark):
    """pytest-benchmark's fixture with the machine and its load recorded beside the figure."""
    benchmark.extra_info.update(cpus=os.cpu_count(), load_before=[round(x, 2) for x in os.getloadavg()])
    yield benchmark
    benchmark.extra_info["load_after"] = [round(x, 2) for x in os.getloadavg()]


def reference(benchmark, name: str, function):
    """A setup hook for benchmark.pedantic that times `function` before every round (untimed by the benchmark
    itself), and a finisher that records its median and the benchmark's ratio to it as extra_info."""
    seconds = []

    def setup():
        start = time.perf_counter()
        function()
        seconds.append(time.perf_counter() - start)

    def finish():
        median = float(np.median(seconds))
        benchmark.extra_info.update({f"{name}_median_s": median,
                                     f"ratio_to_{name}": benchmark.stats.stats.median / median})

    return setup, finish


def pytest_benchmark_update_machine_info(config, machine_info):
    """The machine as its figures need it: its CPU count beside pytest-benchmark's CPU and Python, not its name."""
    machine_info.pop("node", None)
    machine_info["cpus"] = os.cpu_count()
