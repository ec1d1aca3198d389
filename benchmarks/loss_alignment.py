"""Does a lower self-supervised loss mean a better Θ? Each loss term against accuracy, on random problems.

    nice -n 10 .venv/bin/python benchmarks/loss_alignment.py --part scaling       # (c) Θ → cΘ, ~5 s
    nice -n 10 .venv/bin/python benchmarks/loss_alignment.py --part perturbation  # (b) Spearman, ~40 s
    nice -n 10 .venv/bin/python benchmarks/loss_alignment.py --part probes        # which Θ signs fool the loss
    nice -n 10 .venv/bin/python benchmarks/loss_alignment.py --part trajectories  # (a) learners' Θ paths, ~60 s
    nice -n 10 .venv/bin/python benchmarks/loss_alignment.py --part sweep         # one Θ component at a time
    nice -n 10 .venv/bin/python benchmarks/loss_alignment.py --part reg           # reg weight vs recovery, ~90 s
    nice -n 10 .venv/bin/python benchmarks/loss_alignment.py --part differ        # α_ground 8 → 0.47, ~90 s
    nice -n 10 .venv/bin/python benchmarks/loss_alignment.py --part floor         # Θ ≥ 0.05 projection, ~60 s
    nice -n 10 .venv/bin/python benchmarks/loss_alignment.py --part simulated     # (b) on 4 prepared simulated frames
    nice -n 10 .venv/bin/python benchmarks/loss_alignment.py --part calibration --cache-dir out/loss-alignment \
        --json out/loss-alignment.json   # the test stand-ins on calibration worlds, both readings of reg, ~10 min

Terms are taken apart by weights: l_agree with only λ, l_differ with only α, l_laser with only λ_l (all
on the CQP, so l_laser is 0 by construction), reg = ‖exp Θ‖²; accuracy is the CQP labelling's
size-weighted superpixel accuracy against the planted truth (cqp_env.core.metrics).
"""
import argparse
import tempfile
import time

import numpy as np
from scipy.stats import spearmanr
from tqdm import tqdm

from cqp_env.crf import LossWeights, loss, loss_and_grad, random_problem, solve
from cqp_env.core.metrics import frame_metrics, student_interval

TABLE = LossWeights()
ZERO = (0.0,) * 7
TERMS = {
    "l_agree": LossWeights(alpha=ZERO, lam=TABLE.lam, lam_laser=0.0, reg=0.0),
    "l_differ": LossWeights(alpha=TABLE.alpha, lam=ZERO, lam_laser=0.0, reg=0.0),
    "l_laser": LossWeights(alpha=ZERO, lam=ZERO, lam_laser=TABLE.lam_laser, reg=0.0),
}
COLUMNS = ["l_agree", "l_differ", "l_laser", "data", "reg", "total", "accuracy"]
BIAS = [0, 0, 0, 1.5, 0, 0, 0]  # the switch of scenarios/problems_switch_small.yaml


def terms(problems, theta) -> dict:
    """Per-term loss (summed over problems, reg once) and mean CQP accuracy at Θ."""
    out = {name: loss(problems, theta, weights=w) for name, w in TERMS.items()}
    out["data"] = out["l_agree"] + out["l_differ"] + out["l_laser"]
    out["reg"] = float(np.exp(2.0 * np.asarray(theta)).sum())
    out["total"] = out["data"] + out["reg"]
    out["accuracy"] = float(np.mean([frame_metrics(p, solve(p, theta).labels)["accuracy"] for p in problems]))
    return out


def problems_of(bias: bool, count: int = 2):
    """m = 300 random problems like the scenario's, before (no bias) or after (building bias) the switch."""
    return [random_problem(300, seed=10 + k, bias=BIAS if bias else None) for k in range(count)]


def print_rows(title, rows, labels):
    print(f"\n{title}")
    print(f"{'':>22}" + "".join(f"{c:>10}" for c in COLUMNS))
    for label, row in zip(labels, rows):
        print(f"{label:>22}" + "".join(f"{row[c]:>10.3f}" if c == "accuracy" else f"{row[c]:>10.1f}" for c in COLUMNS))


def part_scaling():
    """(c) The data terms must not change along Θ → cΘ for c > 0 (the CQP is scale invariant); reg does."""
    for bias in (False, True):
        problems = problems_of(bias)
        base = np.ones(21) + np.random.default_rng(0).normal(0, 0.3, 21)
        scales = [0.01, 0.1, 0.5, 1.0, 2.0, 3.0, -1.0]
        rows = [terms(problems, c * base) for c in scales]
        print_rows(f"(c) Θ = c·(1 + 0.3·N(0,1)), {'after' if bias else 'before'} the switch (2 problems, m = 300)",
                   rows, [f"c = {c}" for c in scales])
        data = np.array([r["data"] for r, c in zip(rows, scales) if c > 0])
        print(f"    data term over c > 0: max − min = {data.max() - data.min():.2e} (relative "
              f"{(data.max() - data.min()) / data.mean():.1e})")
        data_only = LossWeights(reg=0.0)
        norms = [np.linalg.norm(loss_and_grad(problems, c * base, weights=data_only)[1]) for c in scales]
        print("    ‖∇Θ data‖ (∝ 1/c): " + ", ".join(f"c = {c}: {n:.3g}" for c, n in zip(scales, norms))
              + f"; ‖∇Θ reg‖ at c = 1: {np.linalg.norm(2 * np.exp(2 * base)):.3g}")


def correlations(rows):
    """Spearman ρ of each term against accuracy (negative = lower loss goes with higher accuracy)."""
    acc = np.array([r["accuracy"] for r in rows])
    return {c: spearmanr([r[c] for r in rows], acc)[0] if np.ptp([r[c] for r in rows]) > 0 else float("nan")
            for c in COLUMNS[:-1]}


def part_perturbation(problems=None, samples=150, label="random problems"):
    """(b) Θ = 1 + σ·N(0,1) (signs may flip) and Θ = exp(σ·N(0,1)) (always positive): Spearman per term."""
    cases = [(bias, problems) for bias in (False, True)] if problems is None else [(None, problems)]
    rng = np.random.default_rng(1)
    for bias, given in cases:
        probs = given if given is not None else problems_of(bias)
        where = label if bias is None else f"{label}, {'after' if bias else 'before'} the switch"
        for kind, sigma in (("additive", 0.5), ("additive", 1.0), ("multiplicative", 0.5), ("multiplicative", 1.0)):
            draws = rng.normal(0, sigma, (samples, 21))
            thetas = 1.0 + draws if kind == "additive" else np.exp(draws)
            rows = [terms(probs, t) for t in tqdm(thetas, desc=f"{kind} σ={sigma}", leave=False)]
            rho = correlations(rows)
            acc = np.array([r["accuracy"] for r in rows])
            print(f"(b) {where}: {kind} σ = {sigma}, {samples} Θ, accuracy {acc.mean():.3f} ± {acc.std():.3f} "
                  f"(Θ=1: {terms(probs, np.ones(21))['accuracy']:.3f}); Spearman(term, accuracy): "
                  + ", ".join(f"{k} {v:+.2f}" for k, v in rho.items()))


def truth_terms(problem) -> dict:
    """l_agree and l_differ (per class) of the planted truth as μ (one-hot): what a perfect segmentation pays."""
    lam, alpha = np.asarray(TABLE.lam), np.asarray(TABLE.alpha)
    has = (problem.agree >= 0) & (problem.gt >= 0)
    agree = float((2.0 * lam[problem.agree[has]] * (problem.agree[has] != problem.gt[has])).sum())
    known = np.flatnonzero(problem.gt >= 0)
    excluded = problem.differ[known, problem.gt[known]]
    differ = np.bincount(problem.gt[known][excluded], weights=alpha[problem.gt[known][excluded]], minlength=7)
    return {"l_agree": agree, "l_differ": differ}


def differ_by_class(problems, theta) -> np.ndarray:
    """l_differ split by class p (α one-hot) at Θ."""
    return np.array([loss(problems, theta, weights=LossWeights(alpha=tuple(TABLE.alpha[p] * (q == p) for q in range(7)),
                                                                 lam=ZERO, lam_laser=0.0, reg=0.0))
                     for p in range(7)])


def part_probes():
    """Why a bad Θ scores low: sign patterns of Θ, what μ looks like there, and what the planted truth pays."""
    for bias in (False, True):
        problems = problems_of(bias)
        truth = [truth_terms(p) for p in problems]
        ground_low = np.r_[1.0, 0.3, np.ones(19)]
        print(f"\n{'after' if bias else 'before'} the switch: the planted truth as μ pays l_agree "
              f"{sum(t['l_agree'] for t in truth):.1f}, l_differ by class "
              f"{np.round(sum(t['l_differ'] for t in truth), 1).tolist()}; the CQP's l_differ by class at Θ = 1 "
              f"{np.round(differ_by_class(problems, np.ones(21)), 1).tolist()}, at unary[ground] = 0.3 "
              f"{np.round(differ_by_class(problems, ground_low), 1).tolist()}")
    probes = {"Θ = 1": np.ones(21), "Θ = 0.1": np.full(21, 0.1),
              "unary = −1": np.r_[-np.ones(7), np.ones(14)], "on_diag = −1": np.r_[np.ones(7), -np.ones(7), np.ones(7)],
              "off_diag = −1": np.r_[np.ones(14), -np.ones(7)], "pairwise = −1": np.r_[np.ones(7), -np.ones(14)],
              "Θ = −1": -np.ones(21), "Θ = −3": np.full(21, -3.0),
              "unary=1, pair=−3": np.r_[np.ones(7), np.full(14, -3.0)],
              "unary[ground] = 0.05": np.r_[1.0, 0.05, np.ones(19)]}
    for bias in (False, True):
        problems = problems_of(bias)
        rows = [terms(problems, t) for t in probes.values()]
        print_rows(f"probes, {'after' if bias else 'before'} the switch (2 problems, m = 300)", rows, list(probes))
    from cqp_env.crf.cqp import coefficients, fixed_point_step, initial_mu  # noqa: PLC0415
    from cqp_env.crf.reduction import reduce_problem  # noqa: PLC0415

    problem = problems_of(True)[1]  # the one with ground
    reduction = reduce_problem(problem)
    print("\nμ after 25 iterations (loss's unrolled solver), after the switch: mean max_p μ, share of exact zeros, "
          f"mean μ on the unary's top class, max μ_ground (truth: {np.mean(problem.gt == 1):.2f} of superpixels ground)")
    for name, theta in probes.items():
        coef = coefficients(reduction, theta)
        mu = initial_mu(coef)
        for _ in range(25):
            mu = fixed_point_step(reduction, coef, mu).mu_next
        top = reduction.unary.argmax(1)
        print(f"{name:>22}: {mu.max(1).mean():.3f}  {np.mean(mu == 0):.3f}  {mu[np.arange(len(mu)), top].mean():.3f}"
              f"  {mu[:, 1].max():.3f}")


def part_trajectories(learners=("frozen", "adagrad", "rmsprop", "vsgd", "sgd:lr=0.001"), seed=0):
    """(a) Per-term loss and accuracy at the Θ each learner holds, every 10th frame of problems_switch_small."""
    from cqp_env.online.env import SegmentationStream  # noqa: PLC0415
    from cqp_env.runs.runner import THETA_COLUMNS, run_episode  # noqa: PLC0415
    from cqp_env.scenarios import load_scenario  # noqa: PLC0415
    from cqp_env.testing import resolve_scenario  # noqa: PLC0415
    from learners import make_from_spec  # noqa: PLC0415

    spec = load_scenario(resolve_scenario("problems_switch_small"))
    pooled = []
    for name in learners:
        env = SegmentationStream(spec)
        rows, _ = run_episode(env, make_from_spec(name), seed, label=name)
        picked = [r for r in rows if r["frame"] % 10 == 9]
        found = []
        for r in picked:
            theta = np.array([r[c] for c in THETA_COLUMNS])
            found.append(terms([env.scenario_frames.frame(r["frame"]).problem], theta))
            found[-1]["theta"] = theta
        env.close()
        pooled += found
        print_rows(f"(a) {name}, seed {seed}: at the Θ held when frame f is segmented (switch after frame 30)",
                   found, [f"frame {r['frame']}" for r in picked])
        last = found[-1]["theta"]
        print(f"    final Θ: unary {np.round(last[:7], 2).tolist()}, on {np.round(last[7:14], 2).tolist()}, "
              f"off {np.round(last[14:], 2).tolist()}")
    rho = correlations(pooled)
    print("(a) pooled over learners and frames: Spearman(term, accuracy): "
          + ", ".join(f"{k} {v:+.2f}" for k, v in rho.items()))


def compare_weights(variants, learners=("frozen", "adagrad", "rmsprop", "vsgd", "sgd:lr=0.001"), seeds=(0, 1)):
    """Post-switch recovery on problems_switch_small (2 seeds) under each loss-weight setting (a LossWeights dict)."""
    from cqp_env.testing import compare_learners  # noqa: PLC0415

    for k, weights in enumerate(variants):
        chosen = [name for name in learners if name != "frozen" or k == 0]  # frozen ignores the loss
        table = compare_learners(chosen, "problems_switch_small", seeds=seeds, within=20,
                                 env_options={"loss_weights": weights})
        print(f"\nloss_weights = {weights}\n{table}")


def part_reg():
    """The regulariser weight of Eq. 4.10 (a LossWeights setting) against recovery."""
    compare_weights([{"reg": 1.0}, {"reg": 0.1}, {"reg": 0.01}])


def part_differ():
    """Diagnostic, not a proposed default: α_ground of Table 4.1 (8.0) set to λ_ground (0.47)."""
    alpha = list(TABLE.alpha)
    alpha[1] = TABLE.lam[1]
    compare_weights([{"reg": 1.0}, {"alpha": alpha}, {"alpha": alpha, "reg": 0.01}])


def part_sweep(values=(-0.3, 0.05, 0.3, 1.0, 3.0)):
    """One Θ component at a time (the others at 1): where each term is lowest against where accuracy is highest."""
    names = [f"{part}[{p}]" for part in ("unary", "on", "off") for p in range(7)]
    for bias in (False, True):
        problems = problems_of(bias)
        print(f"\nsweep of one component over {list(values)}, {'after' if bias else 'before'} the switch: "
              "value minimising each term | value maximising accuracy (accuracy there; at Θ = 1)")
        for i in range(21):
            rows = []
            for v in values:
                theta = np.ones(21)
                theta[i] = v
                rows.append(terms(problems, theta))
            best = {c: values[int(np.argmin([r[c] for r in rows]))] for c in ("l_agree", "l_differ", "data", "total")}
            acc = [r["accuracy"] for r in rows]
            print(f"{names[i]:>9}: " + ", ".join(f"{c} {v:+.2f}" for c, v in best.items())
                  + f" | accuracy {values[int(np.argmax(acc))]:+.2f} ({max(acc):.3f}; {acc[values.index(1.0)]:.3f})"
                  + "   data: " + " ".join(f"{r['data']:.1f}" for r in rows)
                  + "   acc: " + " ".join(f"{a:.2f}" for a in acc))


class PositiveFloor:
    """A learner whose updates are projected onto Θ ≥ floor (the thesis's Θ ≥ 0 domain of Eq. 3.18)."""

    def __init__(self, inner: str, floor: float):
        self.inner, self.floor = inner, floor
        self.name = f"{inner} (Θ ≥ {floor})"

    def __call__(self):
        import learners  # noqa: PLC0415

        floor, made = self.floor, learners.make_from_spec(self.inner)
        step = made.step

        def projected(obs):
            theta = np.asarray(obs["theta"], dtype=np.float64)
            return np.maximum(theta + step(obs), floor) - theta

        made.step = projected
        return made


def part_floor(learners=("adagrad", "rmsprop", "vsgd", "sgd:lr=0.001"), floor=0.05, seeds=(0, 1)):
    """Θ projected onto Θ ≥ floor after every update (reg = 1) against post-switch recovery, 2 seeds."""
    from cqp_env.testing import compare_learners  # noqa: PLC0415

    table = compare_learners({PositiveFloor(n, floor).name: PositiveFloor(n, floor) for n in learners},
                             "problems_switch_small", seeds=seeds, within=20)
    print(table)


def reference_quality(problems):
    """Per class: agree references, the share of them right, and the superpixels of that true class."""
    agree = np.concatenate([p.agree for p in problems])
    gt = np.concatenate([p.gt for p in problems])
    has = (agree >= 0) & (gt >= 0)
    for c in range(7):
        mine = has & (agree == c)
        print(f"    class {c}: {mine.sum():>4} references, {np.mean(gt[mine] == c) if mine.any() else float('nan'):.2f} "
              f"right; {np.sum(gt == c):>5} superpixels of this class")


def part_simulated(frames=4, cache_dir=None):
    """(b) on prepared simulated frames (needs the shipped perception models; ~5 s a frame), with the
    references' quality and what the planted-truth labelling pays."""
    from cqp_env.crf import FrameProblem  # noqa: PLC0415
    from cqp_env.perception.cache import prepare_source  # noqa: PLC0415

    with tempfile.TemporaryDirectory() as scratch:
        paths = prepare_source(f"synthetic:urban-traffic?frames={frames}&seed=1", cache_dir or scratch)
        problems = [FrameProblem.load(p) for p in paths]
    problems = [p for p in problems if np.any(p.gt >= 0)]
    print(f"{len(problems)} simulated frames, m = {[p.m for p in problems]}; agree references:")
    reference_quality(problems)
    truth = [truth_terms(p) for p in problems]
    at_one = terms(problems, np.ones(21))
    print(f"    truth as μ pays l_agree {sum(t['l_agree'] for t in truth):.1f}, l_differ by class "
          f"{np.round(sum(t['l_differ'] for t in truth), 1).tolist()}; CQP at Θ = 1: l_agree {at_one['l_agree']:.1f}, "
          f"l_differ by class {np.round(differ_by_class(problems, np.ones(21)), 1).tolist()}, accuracy {at_one['accuracy']:.3f}")
    part_perturbation(problems, samples=60, label="simulated urban-traffic frames")


STAND_INS = ("drive-0093", "drive-0071", "drive-0095", "drive-0038", "drive-0021", "drive-0043", "drive-0059")
READINGS = {"step": 1.0, "window": 0.1}  # share of reg·‖exp Θ‖² in a per-frame step: all of it, or 1/B at B = 10


def prepared_world(profile, world, frames, cache_dir):
    """The first `frames` prepared frames of one world of a stand-in (cached under cache_dir)."""
    from cqp_env.crf import FrameProblem  # noqa: PLC0415
    from cqp_env.perception.cache import prepare_source  # noqa: PLC0415

    paths = prepare_source(f"synthetic:{profile}?frames={frames}&seed={world}", cache_dir, workers=1)
    return [FrameProblem.load(path) for path in paths]


def cosine(a, b) -> float:
    """Cosine of the angle between two gradients (0 when either is 0)."""
    norm = np.linalg.norm(a) * np.linalg.norm(b)
    return float(a @ b / norm) if norm > 0 else 0.0


def world_alignment(problems, samples, steps, seed):
    """One world's figures: the per-frame loss terms at Θ = 1, each term's Spearman ρ against accuracy over
    `samples` Θ = exp(0.5·N(0, 1)), the cosine of each term's gradient at Θ = 1 with the oracle surrogate's
    (+1: descending the term is descending towards the ground truth), and, per reading of the regulariser,
    the accuracy and macro F1 the loss's local fit from Θ = 1 (cqp_env.oracle.loss_oracle) reaches."""
    from cqp_env.oracle import OracleBudget, loss_oracle, score, surrogate, surrogate_problem  # noqa: PLC0415

    n, one = len(problems), np.ones(21)
    at_one = terms(problems, one)
    out = {"frozen_accuracy": at_one["accuracy"], "frozen_macro_f1": score(problems, one)[1],
           **{f"{c}_per_frame": at_one[c] / n for c in ("l_agree", "l_differ", "data")}}
    for reading, share in READINGS.items():
        out[f"reg_share_{reading}"] = share * at_one["reg"] / (at_one["data"] / n + share * at_one["reg"])
    rng = np.random.default_rng(seed)
    rows = [terms(problems, t) for t in tqdm(np.exp(rng.normal(0, 0.5, (samples, 21))), desc="Θ samples", leave=False)]
    for row in rows:  # the per-frame step's loss under each reading
        row.update({f"total_{r}": row["data"] / n + share * row["reg"] for r, share in READINGS.items()})
    accuracy = np.array([r["accuracy"] for r in rows])
    for c in ("l_agree", "l_differ", "data", "reg", *(f"total_{r}" for r in READINGS)):
        out[f"rho_{c}"] = float(spearmanr([r[c] for r in rows], accuracy)[0])
    truth_grad = surrogate([surrogate_problem(p) for p in problems], one)[1]
    grads = {name: loss_and_grad(problems, one, weights=w)[1] / n for name, w in TERMS.items() if name != "l_laser"}
    grads["reg"] = 2.0 * np.exp(2.0 * one)
    for name, g in grads.items():
        out[f"cos_{name}"] = cosine(g, truth_grad)
    for reading, share in READINGS.items():
        weights = LossWeights(reg=share)  # the env's per-frame loss with this share of the regulariser
        out[f"cos_total_{reading}"] = cosine(grads["l_agree"] + grads["l_differ"] + share * grads["reg"], truth_grad)
        fit = loss_oracle(problems, weights, budget=OracleBudget(fit_frames=n, batch=min(3, n), steps=steps), seed=seed)
        out[f"fit_{reading}_accuracy"] = fit.accuracy - at_one["accuracy"]
        out[f"fit_{reading}_macro_f1"] = fit.macro_f1 - out["frozen_macro_f1"]
        out[f"fit_{reading}_theta"] = fit.theta.round(3).tolist()
    return out


SUMMARY = [("frozen_accuracy", "acc Θ=1"), ("fit_step_accuracy", "Δacc step"), ("fit_window_accuracy", "Δacc win"),
           ("fit_step_macro_f1", "ΔF1 step"), ("fit_window_macro_f1", "ΔF1 win"), ("l_agree_per_frame", "l_agree"),
           ("l_differ_per_frame", "l_differ"), ("reg_share_step", "reg% step"), ("reg_share_window", "reg% win"),
           ("rho_l_agree", "ρ agree"), ("rho_l_differ", "ρ differ"), ("rho_total_step", "ρ tot step"),
           ("rho_total_window", "ρ tot win"), ("cos_l_agree", "cos agree"), ("cos_l_differ", "cos differ"),
           ("cos_reg", "cos reg"), ("cos_total_step", "cos step"), ("cos_total_window", "cos win")]


def print_summary(results):
    """Mean ± 95 % interval over worlds per stand-in, then over every (stand-in, world)."""
    print(f"\n{'':>12}" + "".join(f"{label:>16}" for _, label in SUMMARY))
    groups = {profile: [r for r in results if r["profile"] == profile] for profile in dict.fromkeys(r["profile"] for r in results)}
    groups["all"] = results
    for name, rows in groups.items():
        cells = [student_interval([r[key] for r in rows]) for key, _ in SUMMARY]
        print(f"{name:>12}" + "".join(f"{mean:>9.3f} ±{half:.3f}" for mean, half in cells))


def part_calibration(cache_dir=None, stand_ins=STAND_INS, worlds=(2000, 2010, 2020), frames=6, samples=40,
                     steps=100, json_path=None):
    """The study on the frozen world and models: prepared frames of the test stand-ins in calibration worlds
    (docs/design.md "World seeds": 2000–2999), figures per world (world_alignment) and their mean over worlds."""
    import json  # noqa: PLC0415

    from cqp_env.core.storage import write_text_atomic  # noqa: PLC0415

    with tempfile.TemporaryDirectory() as scratch:
        results = []
        for profile in stand_ins:
            for world in tqdm(worlds, desc=profile, leave=False):
                problems = prepared_world(profile, world, frames, cache_dir or scratch)
                results.append({"profile": profile, "world": world, "frames": frames,
                                **world_alignment(problems, samples, steps, seed=world)})
                print(f"{profile} world {world}: " + ", ".join(f"{label} {results[-1][key]:+.3f}" for key, label in SUMMARY))
    print_summary(results)
    if json_path:
        write_text_atomic(json_path, json.dumps({"worlds": list(worlds), "frames": frames, "samples": samples,
                                                 "steps": steps, "readings": READINGS, "results": results}, indent=1))


PARTS = {"scaling": part_scaling, "perturbation": part_perturbation, "probes": part_probes,
         "trajectories": part_trajectories, "reg": part_reg, "differ": part_differ, "sweep": part_sweep,
         "floor": part_floor, "simulated": part_simulated, "calibration": part_calibration}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--part", choices=sorted(PARTS), nargs="+", default=["scaling", "probes"])
    parser.add_argument("--cache-dir", help="keep the prepared simulated frames here (default: a temporary folder)")
    parser.add_argument("--stand-ins", nargs="+", default=list(STAND_INS), help="calibration: stand-in profiles")
    parser.add_argument("--worlds", type=int, nargs="+", default=[2000, 2010, 2020],
                        help="calibration: world seeds (docs/design.md 'World seeds': the calibration range 2000–2999)")
    parser.add_argument("--frames", type=int, default=6, help="calibration: prepared frames per world")
    parser.add_argument("--json", help="calibration: write every world's figures to this file")
    args = parser.parse_args()
    bad = [w for w in args.worlds if not 2000 <= w <= 2999]
    if bad or args.frames < 1:
        parser.error(f"--worlds must lie in the calibration range 2000–2999 (got {bad}) and --frames be ≥ 1")
    options = {"simulated": {"cache_dir": args.cache_dir},
               "calibration": {"cache_dir": args.cache_dir, "stand_ins": args.stand_ins, "worlds": args.worlds,
                               "frames": args.frames, "json_path": args.json}}
    for part in args.part:
        started = time.perf_counter()
        PARTS[part](**options.get(part, {}))
        print(f"[{part}: {time.perf_counter() - started:.0f} s]")


if __name__ == "__main__":
    main()
