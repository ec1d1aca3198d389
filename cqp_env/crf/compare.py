"""The solver comparison of §3.4 (Table 3.2 methods, Figure 3.12): time and objective of CQP, QP, LBP, ICM,
MCMC, HOP and a general-purpose constrained optimiser on random problems of growing size.

Every method solves the same Θ-weighted CRF of a `random_problem` (seeded; laser segments chosen so that
m = 1600 reduces to ~400 nodes, as in the thesis). Each is run once untimed (imports, caches: CQP keeps
its per-frame reduction, as in learning) and then timed `repeats` times; "cqp+reduction" also pays for
building the reduction. Objectives are Eq. 4.4a of the labels, without the group constraint so that all
methods are comparable; "groups kept" is the share of laser segments left unsplit, and accuracy is
measured against the planted ground truth.
"""
from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cqp_env.crf.general import solve_general
from cqp_env.crf.model import objective
from cqp_env.crf.random_problem import random_problem
from cqp_env.crf.reduction import reduce_problem
from cqp_env.crf.solve import solve
from cqp_env.core.palette import METHOD_STYLE
from cqp_env.core.storage import atomic_open, write_bytes_atomic
# matplotlib is imported inside the plotting function: it is slow to load and the comparison's numbers need none of it

METHODS = ("cqp", "cqp+reduction", "qp", "lbp", "icm", "mcmc", "hop")
GENERAL = "slsqp"
CURVE_SIZES = (50, 100, 200, 400, 800, 1600, 3200)
THESIS_SIZE = 1600
# laser segments covering most superpixels, ground included: m = 1600 reduces to ~400 nodes (§3.4)
PROBLEM_KNOBS = dict(group_ground=True, coverage=0.98, segment_size=16, laser_miss=0.02)
MIN_TIMED, MAX_RUNS = 0.5, 50  # fast methods are re-run until this much time is measured (load noise)
GENERAL_BUDGET = 60.0  # seconds: the general optimiser's time limit per size


@dataclass
class Measurement:
    """One method at one size: wall times of the timed runs, objective, share of unsplit laser segments."""

    method: str
    m: int
    reduced: int
    seconds: list = field(default_factory=list)
    cpu_seconds: list = field(default_factory=list)
    objective: float = float("nan")
    groups_kept: float = float("nan")
    accuracy: float = float("nan")
    iterations: int = 0
    note: str = ""

    @property
    def median(self) -> float:
        """Median wall time of the timed runs [s]."""
        return float(np.median(self.seconds)) if self.seconds else float("nan")

    @property
    def median_cpu(self) -> float:
        """Median CPU time of the timed runs [s]."""
        return float(np.median(self.cpu_seconds)) if self.cpu_seconds else float("nan")


def benchmark_problem(m: int, seed: int = 0):
    """The seeded random problem of size m used by the comparison."""
    return random_problem(m, seed=seed, **PROBLEM_KNOBS)


def accuracy(problem, labels) -> float:
    """Size-weighted share of superpixels with ground truth whose label is the planted class."""
    known = problem.gt >= 0
    return float(np.average(labels[known] == problem.gt[known], weights=problem.size[known])) if known.any() else float("nan")


def groups_kept(problem, labels) -> float:
    """Share of laser segments whose superpixels all carry one label."""
    if problem.n_groups == 0:
        return 1.0
    member = problem.group >= 0
    group, lab = problem.group[member], labels[member]
    low = np.full(problem.n_groups, np.iinfo(np.int64).max)
    high = np.full(problem.n_groups, -1)
    np.minimum.at(low, group, lab)
    np.maximum.at(high, group, lab)
    return float(np.mean(low == high))


def _run(problem, theta, method, pairwise, options):
    if method == "cqp+reduction":
        return solve(problem, theta, "cqp", pairwise=pairwise)
    if method == GENERAL:
        return solve_general(problem, theta, pairwise, **options)
    return solve(problem, theta, method, pairwise=pairwise, **options)


def measure(problem, theta, method: str, pairwise: str, repeats: int, min_timed: float = MIN_TIMED,
            **options) -> Measurement:
    """Warm up once, then time at least `repeats` runs of `method`, more (up to MAX_RUNS) until `min_timed` s."""
    reduced = reduce_problem(problem, pairwise, constrained=True).w
    result = Measurement(method, problem.m, reduced)
    solution = _run(problem, theta, method, pairwise, options) if method != GENERAL else None
    while len(result.seconds) < repeats or (
            method != GENERAL and sum(result.seconds) < min_timed and len(result.seconds) < MAX_RUNS):
        # a fresh copy has no cached reduction, so "cqp+reduction" pays for building it
        target = dataclasses.replace(problem) if method == "cqp+reduction" else problem
        start, start_cpu = time.perf_counter(), time.process_time()
        solution = _run(target, theta, method, pairwise, options)
        result.seconds.append(time.perf_counter() - start)
        result.cpu_seconds.append(time.process_time() - start_cpu)
    result.objective = objective(problem, theta, solution.labels, constrained=False, pairwise=pairwise)
    result.groups_kept = groups_kept(problem, solution.labels)
    result.accuracy = accuracy(problem, solution.labels)
    result.iterations = int(solution.iterations)
    if not solution.converged:
        result.note = "not converged" if method != GENERAL else f"stopped at the {options.get('time_limit')} s limit"
    return result


def run_comparison(sizes=CURVE_SIZES, repeats: int = 3, pairwise: str = "contrast", seed: int = 0,
                   general_budget: float = GENERAL_BUDGET, methods=METHODS, progress: bool = True,
                   saved: dict | None = None, on_result=None, min_timed: float = MIN_TIMED) -> list:
    """Measure every method at every size (ascending); `saved` maps (method, m) to earlier Measurements to reuse.

    The general optimiser runs once per size with `general_budget` as its time limit; a size is skipped
    (with a note) once a smaller one hit the limit, or when the time predicted from the previous size
    (cubic in the reduced size, a rough guide since iteration counts vary) exceeds 3× the budget.
    """
    sizes = sorted(int(m) for m in sizes)
    if not sizes or sizes[0] < 2:
        raise ValueError(f"sizes must be integers ≥ 2, got {sizes}")
    if int(repeats) != repeats or repeats < 1:
        raise ValueError(f"repeats must be an integer ≥ 1, got {repeats!r}")
    theta = np.ones(21)
    saved = saved or {}
    results, general_last = [], None
    jobs = [(m, method) for m in sizes for method in (*methods, GENERAL)]
    bar = tqdm(jobs, desc="solver comparison", unit="run", disable=not progress)
    problem = None
    for m, method in bar:
        bar.set_postfix_str(f"m={m} {method}")
        if (method, m) in saved:
            result = saved[(method, m)]
        else:
            if problem is None or problem.m != m:
                problem = benchmark_problem(m, seed)
            if method == GENERAL:
                result = _general(problem, theta, pairwise, general_budget, general_last)
            else:
                result = measure(problem, theta, method, pairwise, repeats, min_timed)
            if on_result is not None:
                on_result(result)
        if method == GENERAL and result.seconds:
            general_last = result
        results.append(result)
    return results


def _general(problem, theta, pairwise, budget, last):
    reduced = reduce_problem(problem, pairwise, constrained=True).w
    if last is not None:
        if last.note:
            return Measurement(GENERAL, problem.m, reduced, note="skipped: the previous size hit the time limit")
        predicted = last.median * (reduced / max(last.reduced, 1)) ** 3
        if predicted > 3 * budget:
            return Measurement(GENERAL, problem.m, reduced,
                               note=f"skipped: predicted {predicted:.0f} s > 3 × {budget:.0f} s")
    return measure(problem, theta, GENERAL, pairwise, 1, time_limit=budget)


def format_table(results, m: int = THESIS_SIZE) -> str:
    """The comparison table at size m: median wall and CPU time, time and objective relative to CQP, groups kept."""
    rows = [r for r in results if r.m == m]
    cqp = next((r for r in rows if r.method == "cqp"), None)
    if cqp is None:
        raise ValueError(f"no CQP measurement at m={m}; sizes measured: {sorted({r.m for r in results})}")
    lines = [f"m = {m} superpixels, {cqp.reduced} reduced nodes, median of ≥ {min(len(r.seconds) for r in rows if r.seconds)} timed runs",
             f"{'method':<15}{'median time':>13}{'CPU time':>11}{'× CQP':>8}{'× CQP CPU':>11}{'objective/CQP':>15}"
             f"{'groups kept':>13}{'accuracy':>10}"
             f"{'iterations':>12}  note"]
    for r in rows:
        if not r.seconds:
            lines.append(f"{r.method:<15}{'—':>13}{'—':>11}{'—':>8}{'—':>11}{'—':>15}{'—':>13}{'—':>10}{'—':>12}  {r.note}")
            continue
        lines.append(f"{r.method:<15}{_duration(r.median):>13}{_duration(r.median_cpu):>11}{r.median / cqp.median:>8.1f}"
                     f"{r.median_cpu / cqp.median_cpu:>11.1f}"
                     f"{r.objective / cqp.objective:>15.4f}{r.groups_kept:>13.2f}{r.accuracy:>10.3f}"
                     f"{r.iterations:>12}  {r.note}")
    return "\n".join(lines)


def format_curve(results, cpu: bool = False) -> str:
    """Median wall (or CPU) time of every method (columns) at every size (rows): the data of Figure 3.12."""
    methods = list(dict.fromkeys(r.method for r in results))
    sizes = sorted({r.m for r in results})
    cell = {(r.method, r.m): r for r in results}
    lines = [f"{'m':>6}{'w':>6}" + "".join(f"{name:>15}" for name in methods)]
    for m in sizes:
        reduced = next(r.reduced for r in results if r.m == m)
        lines.append(f"{m:>6}{reduced:>6}" + "".join(
            f"{_duration(_time(cell[(name, m)], cpu)) if (name, m) in cell and cell[(name, m)].seconds else '—':>15}"
            for name in methods))
    return "\n".join(lines)


def _time(result, cpu: bool) -> float:
    return result.median_cpu if cpu else result.median


def _duration(seconds: float) -> str:
    return f"{seconds * 1e3:.1f} ms" if seconds < 1 else f"{seconds:.2f} s"


def plot_curve(results, path) -> Path:
    """Log-log plot of median CPU time (robust to other load on the machine) against m, written atomically as PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    figure, axes = plt.subplots(figsize=(8.5, 4.5))
    for method in dict.fromkeys(r.method for r in results):
        points = sorted((r.m, r.median_cpu) for r in results if r.method == method and r.cpu_seconds)
        if points:
            xs, ys = zip(*points)
            colour, marker = METHOD_STYLE.get(method, (None, "o"))
            axes.loglog(xs, ys, marker=marker, color=colour, label=method)
    axes.set_xlabel("superpixels m (CRF nodes)")
    axes.set_ylabel("median solve CPU time [s]")
    axes.set_title("Inference time against problem size (cf. thesis Figure 3.12)")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    figure.tight_layout()
    with atomic_open(path) as handle:
        figure.savefig(handle, format="png", dpi=120)
    plt.close(figure)
    return path


def save_results(results, path, settings: dict) -> Path:
    """Write settings and measurements as JSON, atomically."""
    payload = {"settings": settings, "results": [dataclasses.asdict(r) for r in results]}
    text = json.dumps(payload, indent=1, allow_nan=True).encode()
    return write_bytes_atomic(path, text)


def load_results(path, settings: dict) -> dict:
    """Measurements saved by `save_results` under the same settings, keyed by (method, m); {} otherwise."""
    path = Path(path)
    if not path.exists():
        return {}
    try:
        payload = json.loads(path.read_text())
        if payload.get("settings") != settings:
            return {}
        return {(r["method"], r["m"]): Measurement(**r) for r in payload["results"]}
    except (ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path}: not a solver comparison results file ({error})") from error


def run_and_report(sizes=CURVE_SIZES, repeats: int = 3, pairwise: str = "contrast", seed: int = 0,
                   general_budget: float = GENERAL_BUDGET, out=None, resume: bool = False,
                   table_size: int = THESIS_SIZE, progress: bool = True, echo=print,
                   min_timed: float = MIN_TIMED) -> list:
    """Run the comparison, print the table at `table_size` and the curve; with `out`, save JSON and the PNG plot.

    With `resume`, measurements already in `out`/solver_comparison.json under the same settings are kept
    and each new one is saved as soon as it is taken, so an interrupted run continues where it stopped.
    """
    settings = dict(sizes=sorted(int(m) for m in sizes), repeats=int(repeats), pairwise=pairwise, seed=int(seed),
                    general_budget=float(general_budget), knobs=PROBLEM_KNOBS)
    json_path = Path(out) / "solver_comparison.json" if out is not None else None
    saved = load_results(json_path, settings) if (resume and json_path is not None) else {}
    taken = list(saved.values())

    def keep(result):
        taken.append(result)
        if json_path is not None:
            save_results(taken, json_path, settings)

    results = run_comparison(sizes, repeats, pairwise, seed, general_budget, progress=progress, saved=saved,
                             on_result=keep, min_timed=min_timed)
    if table_size in settings["sizes"]:
        echo(format_table(results, table_size))
        echo("")
    echo("median wall time per size (Figure 3.12):")
    echo(format_curve(results))
    echo("median CPU time per size:")
    echo(format_curve(results, cpu=True))
    for r in results:
        if r.method == GENERAL and r.note:
            echo(f"{GENERAL} at m={r.m}: {r.note}")
    if json_path is not None:
        save_results(results, json_path, settings)
        echo(f"saved {json_path} and {plot_curve(results, Path(out) / 'solver_times.png')}")
    return results
