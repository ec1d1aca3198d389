"""The learners package: registry and specs, validation, state round trips, the reset rule, the wrappers."""
import doctest
import inspect
import re
import importlib
import json

import numpy as np
import pytest

import learners
from learners.protocol import Learner

DIM = 21


def run(learner, grads, theta0=None, extra=None):
    """Feed a gradient sequence; return the Θ trajectory (Θ after each step)."""
    theta = np.ones(DIM) if theta0 is None else np.array(theta0, dtype=float)
    out = []
    for t, grad in enumerate(grads):
        obs = {"theta": theta, "grad": grad, "loss": float(np.sum(grad ** 2)), **((extra or {}).get(t, {}))}
        theta = theta + learner.step(obs)
        out.append(theta)
    return np.array(out)


def noisy_grads(seed, steps=40):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(steps, DIM)) * rng.choice([0.01, 1.0], size=(steps, DIM))


# ---------------------------------------------------------------- registry and specs
def test_available_lists_every_policy():
    assert set(learners.available()) >= {"frozen", "sgd", "adagrad", "adagrad-reset", "adadelta", "rmsprop",
                                         "adam", "vsgd", "cocob", "drift-reset", "partial"}


def test_unknown_name_lists_the_available_ones():
    with pytest.raises(KeyError, match="unknown learner 'adagrd'.*adagrad-reset.*frozen"):
        learners.make("adagrd")


def test_underscore_and_hyphen_names_are_the_same_learner():
    assert type(learners.make("adagrad_reset")) is type(learners.make("Adagrad-Reset"))


def test_register_a_new_policy():
    @learners.register("test-sign-sgd")
    class SignSGD(Learner):
        def update(self, obs, grad):
            return -0.1 * np.sign(grad)

    opt = learners.make("test_sign_sgd")
    opt.reset([0.0, 0.0])
    np.testing.assert_array_equal(opt.step({"theta": [0, 0], "grad": [3.0, -0.2], "loss": 0}), [-0.1, 0.1])
    with pytest.raises(ValueError, match="already registered"):
        learners.register("sgd")(SignSGD)
    with pytest.raises(TypeError, match="not a subclass"):
        learners.register("nope")(object)


@pytest.mark.parametrize("spec, name, hyper", [
    ("adagrad", "adagrad", {}),
    ("adagrad:lr=0.05", "adagrad", {"lr": 0.05}),
    ("adagrad-reset:delta=1e-3,v=5", "adagrad-reset", {"delta": 1e-3, "v": 5}),
    ("adam:betas=(0.8,0.99),amsgrad=true", "adam", {"betas": (0.8, 0.99), "amsgrad": True}),
    ("partial:inner=adagrad,lr=0.1", "partial", {"inner": "adagrad", "lr": 0.1}),
    ("drift-reset:detector=adwin", "drift-reset", {"detector": "adwin"}),
    ("drift-reset:detector='adwin:delta=0.01,clock=8',lr=0.1", "drift-reset",
     {"detector": "adwin:delta=0.01,clock=8", "lr": 0.1}),
    (" sgd : lr = 0.5 , nesterov=False,momentum=0.9", "sgd", {"lr": 0.5, "nesterov": False, "momentum": 0.9}),
])
def test_parse_spec(spec, name, hyper):
    assert learners.parse_spec(spec) == (name, hyper)
    assert learners.make_from_spec(spec).name == name


@pytest.mark.parametrize("spec, message", [
    (":lr=1", "missing learner name"),
    ("sgd:lr", "not of the form key=value"),
    ("sgd:lr=1,lr=2", "given twice"),
    ("sgd:learning_rate=0.1", "unknown hyperparameter 'learning_rate'"),
])
def test_bad_specs(spec, message):
    with pytest.raises((ValueError, TypeError), match=message):
        learners.make_from_spec(spec)


# ---------------------------------------------------------------- validation
@pytest.mark.parametrize("name, hyper, message", [
    ("sgd", {"lr": -0.1}, r"'lr' must be a real number in \(0, inf\), got -0.1"),
    ("sgd", {"lr": "fast"}, "'lr' must be a real number.*got 'fast'"),
    ("sgd", {"nesterov": True}, "nesterov=True needs momentum > 0"),
    ("sgd", {"momentum": float("nan")}, "'momentum'.*got nan"),
    ("adagrad", {"lr_decay": -1}, "'lr_decay'"),
    ("adagrad", {"eps": -1e-10}, "'eps'"),
    ("adagrad-reset", {"v": 2.5}, "'v' must be an integer in \\[1, inf\\), got 2.5"),
    ("adagrad-reset", {"delta": 0}, "'delta'"),
    ("adadelta", {"rho": 1.5}, "'rho'.*got 1.5"),
    ("rmsprop", {"centered": "yes"}, "'centered' must be a boolean, got 'yes'"),
    ("adam", {"betas": (0.9, 1.0)}, "'betas' must be a pair"),
    ("adam", {"betas": 0.9}, "'betas' must be a pair"),
    ("vsgd", {"n0": 0}, "'n0'"),
    ("cocob", {"alpha": 0}, "'alpha'"),
    ("drift-reset", {"detector": "cusum"}, "unknown detector 'cusum'"),
    ("drift-reset", {"detector": "adwin:delta=2"}, "'delta' must be a real number in \\(0, 1\\)"),
    ("partial", {"inner": "nope"}, "unknown learner 'nope'"),
    ("partial", {"inner": "sgd", "lr": 0}, "'lr'"),
])
def test_hyperparameter_errors_name_parameter_and_value(name, hyper, message):
    with pytest.raises((ValueError, KeyError, TypeError), match=message):
        learners.make(name, **hyper)


def test_step_errors():
    opt = learners.make("adagrad")
    with pytest.raises(RuntimeError, match="call reset"):
        opt.step({"theta": np.ones(DIM), "grad": np.ones(DIM), "loss": 0.0})
    opt.reset(np.ones(DIM))
    with pytest.raises(ValueError, match=r"obs\['grad'\] has shape \(20,\), expected \(21,\)"):
        opt.step({"theta": np.ones(DIM), "grad": np.ones(20), "loss": 0.0})
    with pytest.raises(ValueError, match=r"obs\['grad'\] is not finite"):
        opt.step({"theta": np.ones(DIM), "grad": np.full(DIM, np.nan), "loss": 0.0})
    with pytest.raises(KeyError, match="no 'grad'"):
        opt.step({"theta": np.ones(DIM), "loss": 0.0})
    with pytest.raises(ValueError, match="theta0 must be a finite 1-D array"):
        opt.reset([[1.0]])

    class Broken(Learner):
        def update(self, obs, grad):
            return np.full(3, np.inf)

    broken = Broken()
    broken.reset(np.ones(DIM))
    with pytest.raises(ValueError, match="update returned .* expected a finite array of shape \\(21,\\)"):
        broken.step({"theta": np.ones(DIM), "grad": np.ones(DIM), "loss": 0.0})


# ---------------------------------------------------------------- behaviour
def test_frozen_returns_zeros():
    opt = learners.make("frozen")
    opt.reset(np.ones(DIM))
    for grad in noisy_grads(0, 5):
        delta = opt.step({"theta": np.ones(DIM), "grad": grad * 1e6, "loss": 1.0})
        assert delta.shape == (DIM,) and not delta.any()


def test_adagrad_is_eq_4_12():
    """Θ := Θ − η Diag(G)^(−1/2) Λ with G = Σ Λ Λᵀ, written out directly."""
    grads = noisy_grads(1)
    opt = learners.make("adagrad", eps=0.0)
    opt.reset(np.ones(DIM))
    traj = run(opt, grads)
    theta, g_sum = np.ones(DIM), np.zeros(DIM)
    for t, grad in enumerate(grads):
        g_sum += grad ** 2
        theta = theta - 0.037 * grad / np.sqrt(g_sum)
        np.testing.assert_allclose(traj[t], theta, rtol=1e-13)


ALL_SPECS = ["frozen", "sgd:momentum=0.9", "adagrad", "adagrad-reset:delta=0.02,v=3", "adadelta",
             "rmsprop:centered=True,momentum=0.5", "adam:amsgrad=True", "vsgd:n0=3", "cocob",
             "drift-reset:detector='page-hinkley:min_instances=5,threshold=0.5'",
             "drift-reset:detector=adwin:clock=4", "partial:inner=adam,lr=0.01"]


@pytest.mark.parametrize("spec", ALL_SPECS)
def test_state_dict_round_trip_mid_run_continues_identically(spec):
    grads = noisy_grads(2, 60)
    switch = {t: {"after_switch": int(t >= 45), "window_end": int(t % 5 == 4)} for t in range(60)}
    reference = learners.make_from_spec(spec)
    reference.reset(np.ones(DIM))
    full = run(reference, grads, extra=switch)

    first = learners.make_from_spec(spec)
    first.reset(np.ones(DIM))
    head = run(first, grads[:30], extra=switch)
    snapshot = json.loads(json.dumps(first.state_dict()))  # JSON-able, and survives the round trip exactly
    second = learners.make_from_spec(spec)
    second.load_state_dict(snapshot)
    later = {t - 30: v for t, v in switch.items() if t >= 30}
    tail = run(second, grads[30:], theta0=head[-1], extra=later)
    np.testing.assert_array_equal(np.vstack([head, tail]), full)
    assert spec.startswith("frozen") or not np.array_equal(full[0], full[-1])


def test_load_state_dict_rejects_other_learner_or_hyperparameters():
    opt = learners.make("adagrad", lr=0.1)
    opt.reset(np.ones(DIM))
    with pytest.raises(ValueError, match="snapshot is of learner 'adagrad'"):
        learners.make("sgd").load_state_dict(opt.state_dict())
    with pytest.raises(ValueError, match="hyperparameters"):
        learners.make("adagrad", lr=0.2).load_state_dict(opt.state_dict())


@pytest.mark.parametrize("spec", ALL_SPECS + ["drift-reset:signal=unary_confidence"])
def test_scalar_entries_as_floats_or_as_the_envs_shape_1_arrays_give_the_same_steps(spec):
    """The env hands `loss`, `unary_confidence` as shape-(1,) arrays and flags as numpy ints; plain
    Python scalars must give the very same updates."""
    grads = noisy_grads(4, 30)
    trajectories = []
    for as_array in (False, True):
        opt = learners.make_from_spec(spec)
        opt.reset(np.ones(DIM))
        theta = np.ones(DIM)
        for t, grad in enumerate(grads):
            loss, confidence = float(np.sum(grad ** 2)) * (1 + (t > 20)), 0.5 + 0.3 * (t > 20)
            flags = {"window_end": t % 5 == 4, "switch": t == 21, "after_switch": t > 20}
            if as_array:
                loss, confidence = np.array([loss]), np.array([confidence])
                flags = {key: np.int64(value) for key, value in flags.items()}
            theta = theta + opt.step({"theta": theta, "grad": grad, "loss": loss, "unary_confidence": confidence,
                                      **flags})
            trajectories.append(theta)
    first, second = np.split(np.array(trajectories), 2)
    np.testing.assert_array_equal(first, second)


# ---------------------------------------------------------------- the reset rule (Algorithm 6, line 14)
def reset_run(deltas_wanted, window_end, delta=0.01, v=3):
    """Drive adagrad-reset with hand-built gradients so each step's |ΔΘ| is known; return reset steps."""
    opt = learners.make("adagrad-reset", lr=1.0, eps=0.0, delta=delta, v=v, initial_accumulator_value=1.0)
    opt.reset(np.ones(2))
    moved = []
    for t, (big, end) in enumerate(zip(deltas_wanted, window_end)):
        # with lr = 1 and G = Σg², a gradient g on top of G gives |ΔΘ| = |g| / √(G + g²)
        g_sum = opt.state["sum"]
        grad = np.where(big, 1e3 * np.sqrt(g_sum + 1.0), 1e-6 * np.sqrt(g_sum + 1.0))
        grad[1] = grad[0] if big else 1e-9 * np.sqrt(g_sum[1] + 1.0)
        d = opt.step({"theta": np.ones(2), "grad": grad, "loss": 0.0, "window_end": end})
        moved.append(bool(np.all(np.abs(d) < delta)) is False)
    assert moved == list(deltas_wanted)  # the hand-built sequence really has the intended step sizes
    return opt.state["reset_steps"]


def test_reset_fires_when_v_still_steps_end_at_a_window_end():
    big = [True, False, False, False, False, False]
    ends = [False, False, True, False, False, True]
    # step 3 ends a window after only 2 still steps; step 6 ends one after 5 still steps (>= v = 3)
    assert reset_run(big, ends) == [6]


def test_reset_needs_every_component_still():
    opt = learners.make("adagrad-reset", lr=1.0, delta=0.01, v=2)
    opt.reset(np.ones(2))
    for grad in ([1.0, 1.0], [1e-6, 1.0], [1e-6, 1.0], [1e-6, 1.0]):
        opt.step({"theta": np.ones(2), "grad": grad, "loss": 0.0, "window_end": True})
    assert opt.state["resets"] == 0  # component 1 keeps moving by ~1/√t > δ


def test_reset_not_before_v_steps_and_only_at_window_ends():
    assert reset_run([True, False, False], [True, True, True]) == []   # 2 still steps < v = 3
    assert reset_run([True, False, False, True, False, False, False], [True] * 7) == [7]
    assert reset_run([False] * 6, [False] * 6) == []          # never a window end: never a reset
    assert reset_run([False] * 6, [False, False, True, False, False, True]) == [3, 6]
    assert reset_run([True, False, False, False], [True] * 4, v=3) == [4]


def test_reset_sets_accumulator_to_zero_and_restores_rate():
    opt = learners.make("adagrad-reset", lr=0.5, eps=0.0, delta=0.3, v=1)
    opt.reset(np.ones(1))
    steps = [float(opt.step({"theta": [1.0], "grad": [1.0], "loss": 0.0, "window_end": True})[0]) for _ in range(6)]
    # G grows 1, 2, 3: 0.5/√3 = 0.289 < δ fires the reset after step 3, so step 4 is η again
    expected = [-0.5, -0.5 / np.sqrt(2), -0.5 / np.sqrt(3)] * 2
    np.testing.assert_allclose(steps, expected, rtol=1e-15)
    assert opt.state["reset_steps"] == [3, 6]


# ---------------------------------------------------------------- wrappers
def test_partial_freezes_after_first_switch_for_good():
    grads = noisy_grads(3, 12)
    inner = learners.make("adagrad")
    inner.reset(np.ones(DIM))
    wrapped = learners.make("partial", inner="adagrad")
    wrapped.reset(np.ones(DIM))
    flags = [0, 0, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0]
    for t, grad in enumerate(grads):
        obs = {"theta": np.ones(DIM), "grad": grad, "loss": 0.0, "after_switch": flags[t]}
        d = wrapped.step(obs)
        if t < 4:
            np.testing.assert_array_equal(d, inner.step(obs))
        else:
            assert not d.any()
    assert wrapped.hyper == {"inner": "adagrad", **learners.make("adagrad").hyper}


def test_partial_reads_switch_flag_when_after_switch_is_absent():
    opt = learners.make("partial", inner="sgd", lr=1.0)
    opt.reset(np.zeros(1))
    out = [float(opt.step({"theta": [0.0], "grad": [1.0], "loss": 0.0, "switch": s})[0]) for s in (0, 1, 0)]
    assert out == [-1.0, 0.0, 0.0]


def test_drift_reset_fires_on_a_loss_rise_and_not_on_a_flat_or_falling_loss():
    rng = np.random.default_rng(5)
    grads = np.full((300, DIM), 0.1)

    def resets(losses):
        opt = learners.make("drift-reset")
        opt.reset(np.ones(DIM))
        for grad, loss in zip(grads, losses):
            opt.step({"theta": np.ones(DIM), "grad": grad, "loss": loss})
        return opt.state["reset_steps"]

    flat = 100 * (1 + 0.05 * rng.normal(size=300))
    falling = flat * np.linspace(1.0, 0.3, 300)
    rise = flat.copy()
    rise[200:] *= 1.5
    assert resets(flat) == [] and resets(falling) == []
    fired = resets(rise)
    assert len(fired) == 1 and 200 < fired[0] <= 215


def test_drift_reset_watches_the_chosen_signal():
    opt = learners.make("drift-reset", signal="unary_confidence",
                        detector="page-hinkley:threshold=1,delta=0.02,min_instances=20")
    opt.reset(np.ones(DIM))
    confidence = np.r_[np.full(100, 0.54), np.full(50, 0.60)] + 0.02 * np.random.default_rng(6).normal(size=150)
    for c in confidence:
        opt.step({"theta": np.ones(DIM), "grad": np.full(DIM, 0.1), "loss": 100.0, "unary_confidence": c})
    assert len(opt.state["reset_steps"]) == 1 and 100 < opt.state["reset_steps"][0] <= 125
    with pytest.raises(KeyError, match="no 'unary_confidence' to watch"):
        opt.step({"theta": np.ones(DIM), "grad": np.full(DIM, 0.1), "loss": 1.0})
    with pytest.raises(ValueError, match="'signal' must be an observation key, got 3"):
        learners.make("drift-reset", signal=3)


@pytest.mark.parametrize("module", ["learners", "learners.frozen", "learners.sgd", "learners.adagrad",
                                    "learners.adagrad_reset", "learners.adadelta", "learners.rmsprop",
                                    "learners.adam", "learners.vsgd", "learners.cocob", "learners.drift_reset",
                                    "learners.partial", "learners.detectors", "learners.detectors.adwin",
                                    "learners.detectors.page_hinkley"])
def test_docstring_examples(module):
    result = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0 and result.attempted > 0


# ---------------------------------------------------------------- vSGD and COCOB against closed forms
def test_vsgd_curvature_is_the_true_one_despite_gradient_noise():
    """On f(θ) = ½ h (θ − θ*)² with noisy gradients the slope Cov(θ, g)/Var(θ) finds h (median error
    < 50 %, every component within a factor 5; the noise enters only through the running means), where
    the secant of consecutive noisy gradients is off by a factor of hundreds."""
    rng = np.random.default_rng(0)
    h, target, noise = np.linspace(0.5, 5.0, DIM), np.linspace(-1, 1, DIM), 0.3
    opt = learners.make("vsgd", n0=20, lr0=0.05)
    opt.reset(np.ones(DIM))
    theta, secants, previous = np.ones(DIM), [], None
    for _ in range(400):
        grad = h * (theta - target) + noise * rng.normal(size=DIM)
        if previous is not None:
            secants.append(np.abs((grad - previous[1]) / (theta - previous[0])))
        previous = (theta, grad)
        theta = theta + opt.step({"theta": theta, "grad": grad, "loss": 0.0})
    avg = opt.state["avg"]
    slope = (avg["theta_grad"] - avg["theta"] * avg["grad"]) / (avg["theta_sq"] - avg["theta"] ** 2)
    print("slope / h:", np.round(slope / h, 2))
    ratio = slope / h
    assert 0.8 < np.median(ratio) < 1.5 and np.all((ratio > 0.25) & (ratio < 5))  # seeds 0-5: median 1.1-1.4
    assert np.median(np.median(secants, axis=0) / h) > 50  # the naive secant is swamped by the noise (~500×)
    assert np.abs(theta - target).max() < 0.3               # and vSGD got there


def test_cocob_first_step_and_convergence():
    opt = learners.make("cocob", alpha=100.0)
    opt.reset([0.5])
    # Algorithm 2 with L = |g| = 1, G = 1, Reward = 0, θ_sum = −g = 1: w = w1 + 1 / (1·max(2, 100)) · 1
    assert opt.step({"theta": [0.5], "grad": [1.0], "loss": 0.0})[0] == pytest.approx(-0.01)
    rng = np.random.default_rng(1)
    target = np.linspace(-2, 2, DIM)
    opt.reset(np.zeros(DIM))
    theta = np.zeros(DIM)
    for _ in range(3000):
        grad = (theta - target) + 0.5 * rng.normal(size=DIM)
        theta = theta + opt.step({"theta": theta, "grad": grad, "loss": 0.0})
    assert np.abs(theta - target).max() < 0.3


def test_docs_example_policy_registers_and_steps():
    """The complete policy of docs/learners.md runs as written (its __main__ part is left out here)."""
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "docs" / "learners.md").read_text()
    code = text.split("# my_policies.py\n", 1)[1].split("```", 1)[0]
    exec(compile(code, "docs/learners.md", "exec"), {"__name__": "my_policies"})  # noqa: S102
    opt = learners.make_from_spec("adagrad-floor:floor=0.05")
    opt.reset(np.ones(2))
    delta = opt.step({"theta": np.ones(2), "grad": np.array([2.0, -1e-3]), "loss": 0.0})
    np.testing.assert_allclose(delta, [-0.1, 0.037])  # rate 0.037/2 floored to 0.05; ADAGRAD's first step


def test_an_interval_checks_its_own_bounds_and_a_constraint_is_named():
    from learners.hyperparameters import CHECKED_BY_OWNER, Interval, check_hyperparameters

    for bad, message in (((1.0, 0.0), "low must be < high"), ((0.0, 0.0), "low must be < high"),
                         ((0.0, float("nan")), "high must be a real number"), (("0", 1.0), "low must be a real number")):
        with pytest.raises(ValueError, match=message):
            Interval(*bad)
    with pytest.raises(ValueError, match="closed must be one of both, left, right, neither"):
        Interval(0.0, 1.0, "open")
    assert Interval(0.0, None, "neither").contains(3.0) and not Interval(0.0, 1.0, "left").contains(1.0)

    class Owner:
        pass

    check_hyperparameters(Owner(), {"x": CHECKED_BY_OWNER}, {"x": object()})  # the owner checks it
    with pytest.raises(TypeError, match=r"Owner.constraints\['x'\] must be an Interval, BOOLEAN or CHECKED_BY_OWNER"):
        check_hyperparameters(Owner(), {"x": None}, {"x": 1.0})  # None is not "not checked"


def test_every_learner_and_detector_documents_its_parameters_and_an_example():
    from learners.detectors import DETECTORS
    from learners.registry import _REGISTRY

    for cls in [c for c in [*_REGISTRY.values(), *DETECTORS.values()] if c.__module__.startswith("learners.")]:
        doc = cls.__doc__ or ""
        assert "Parameters\n    ----------" in doc and "Examples\n    --------\n    >>>" in doc, cls.__name__
        named = [p for p in inspect.signature(cls.__init__).parameters if p not in ("self", "extra", "inner_hyper", "hyper")]
        listed = {name for line in re.findall(r"^    (\w[\w, ]*) : ", doc, re.M) for name in line.split(", ")}
        assert set(named) <= listed, (cls.__name__, set(named) - listed)


def test_a_policy_defined_without_a_source_file_is_digested_by_its_code():
    """A class made by exec (as in a notebook) has no file to read: its methods' code versions its runs."""
    def define(step_size):
        code = (f"import learners\nclass Halving(learners.Learner):\n    name = 'halving-{step_size}'\n"
                f"    def step(self, obs):\n        return -{step_size} * obs['grad']\n")
        namespace = {"__name__": "not_imported_policy"}
        exec(compile(code, "<cell>", "exec"), namespace)  # noqa: S102
        return namespace["Halving"]()

    first = learners.source_digest(define(0.5))
    assert first is not None and len(first) == 16
    assert learners.source_digest(define(0.5)) == first
    assert learners.source_digest(define(0.25)) != first
    assert learners.source_digest(learners.make("adagrad")) is None
