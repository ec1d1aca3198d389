"""Page-Hinkley and ADWIN: River's documented example, planted mean shifts, stationary false alarms, ADWIN's bound."""
import json
import math
import random

import numpy as np
import pytest

import learners
from learners.detectors import ADWIN, PageHinkley, make_detector

SEEDS = range(40)


def first_detection(detector, stream):
    for i, x in enumerate(stream):
        if detector.update(x).drift_detected:
            return i
    return None


def detections(detector, stream):
    return [i for i, x in enumerate(stream) if detector.update(x).drift_detected]


def river_stream():
    """The stream of River's documented examples (drift.PageHinkley / drift.ADWIN docstrings)."""
    rng = random.Random(12345)
    return rng.choices([0, 1], k=1000) + rng.choices(range(4, 8), k=1000)


def test_river_documented_examples():
    # River documents "Change detected at index 1006" (PageHinkley) and "... at index 1023" (ADWIN)
    assert detections(PageHinkley(), river_stream()) == [1006]
    assert detections(ADWIN(), river_stream()) == [1023]


# ---------------------------------------------------------------- Page-Hinkley
def test_page_hinkley_detects_planted_rise_within_bounded_delay():
    shift, sd, threshold = 1.0, 0.5, 50.0
    delays = []
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        stream = np.r_[rng.normal(0.5, sd, 1000), rng.normal(0.5 + shift, sd, 500)]
        hit = first_detection(PageHinkley(threshold=threshold), stream)
        assert hit is not None and hit >= 1000, f"seed {seed}: detection at {hit}"
        delays.append(hit - 1000)
    # m_t grows by about (shift − δ) per step after the change: threshold / shift steps, plus noise
    print(f"Page-Hinkley delays (shift {shift}, threshold {threshold}): mean {np.mean(delays):.1f}, max {max(delays)}")
    assert max(delays) <= 1.5 * threshold / shift


def test_page_hinkley_modes():
    rng = np.random.default_rng(0)
    fall = np.r_[rng.normal(2.0, 0.3, 500), rng.normal(1.0, 0.3, 300)]
    assert first_detection(PageHinkley(mode="up"), fall) is None
    assert 500 <= first_detection(PageHinkley(mode="down"), fall) <= 575
    assert 500 <= first_detection(PageHinkley(mode="both"), fall) <= 575
    with pytest.raises(ValueError, match="'mode' must be one of"):
        PageHinkley(mode="sideways")


def test_page_hinkley_stationary_false_alarm_rate():
    n_streams, length, sd = 200, 2000, 0.5
    alarms = sum(first_detection(PageHinkley(), np.random.default_rng(1000 + s).normal(0.5, sd, length)) is not None
                 for s in range(n_streams))
    rate = alarms / n_streams
    # without the −δ drift and the forgetting, P(max_t m_t > h) ≤ P(range of the walk > h) ≈ 2(1 − Φ(h/(2σ√n)))·2
    bound = 4 * (1 - 0.5 * (1 + math.erf(50 / (2 * sd * math.sqrt(length)) / math.sqrt(2))))
    print(f"Page-Hinkley false alarms on N(0.5, {sd}²) streams of {length}: {alarms}/{n_streams}, bound {bound:.3f}")
    assert rate <= bound and rate <= 0.02


# ---------------------------------------------------------------- ADWIN
def epsilon_cut(n0, n1, variance, width, delta, min_length=5):
    """ε_cut of the detector's test for a cut of sizes (n0, n1)."""
    log_term = math.log(2 * math.log(width) / delta)
    m_recip = 1 / (n0 - min_length + 1) + 1 / (n1 - min_length + 1)
    return math.sqrt(2 * m_recip * variance * log_term) + 2 / 3 * log_term * m_recip


def test_adwin_false_alarms_per_check_below_delta():
    delta, clock, length = 0.002, 32, 2000
    alarms = checks = 0
    for seed in range(60):
        rng = np.random.default_rng(seed)
        for stream in (rng.random(length) < 0.3, rng.normal(0.5, 0.15, length)):
            adwin = ADWIN(delta=delta, clock=clock)
            alarms += len(detections(adwin, stream.astype(float)))
            checks += (length - 10) // clock
    print(f"ADWIN false alarms: {alarms} in {checks} checks (δ = {delta})")
    assert alarms / checks <= delta


def test_adwin_detects_within_its_bound_and_drops_the_old_window():
    p0, p1, n0, delta, clock = 0.2, 0.6, 1000, 0.002, 32
    # theorem (Bifet & Gavaldà 2007, 3.1 part 2): once |μ0 − μ1| > 2 ε_cut for the cut at the change, ADWIN
    # shrinks with probability ≥ 1 − δ. Variance of the window: mixture of the two Bernoulli parts.
    bound = None
    for n1 in range(5, 1000):
        w0, w1 = n0 / (n0 + n1), n1 / (n0 + n1)
        mean = w0 * p0 + w1 * p1
        variance = w0 * p0 * (1 - p0) + w1 * p1 * (1 - p1) + w0 * (p0 - mean) ** 2 + w1 * (p1 - mean) ** 2
        if abs(p1 - p0) > 2 * epsilon_cut(n0, n1, variance, n0 + n1, delta):
            bound = n1
            break
    delays = []
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        stream = np.r_[rng.random(n0) < p0, rng.random(1000) < p1].astype(float)
        adwin = ADWIN(delta=delta, clock=clock)
        hit = first_detection(adwin, stream)
        assert hit is not None and hit >= n0, f"seed {seed}: detection at {hit}"
        delays.append(hit - n0)
        # the cut dropped the oldest buckets until no cut remains
        assert adwin.width < hit + 1 and not adwin._has_cut(), f"seed {seed}: width {adwin.width}"
    print(f"ADWIN delays: mean {np.mean(delays):.1f}, max {max(delays)}, bound {bound} + clock {clock}")
    # bucket borders are not exactly at the change, hence the histogram's resolution as slack (1/M)
    assert max(delays) <= bound * (1 + 1 / 5) + clock


def test_adwin_window_statistics_match_the_data():
    rng = np.random.default_rng(3)
    data = rng.normal(size=3000)
    adwin = ADWIN(clock=10**9)  # never checks: a plain exponential histogram of everything
    for x in data:
        adwin.update(x)
    assert adwin.width == 3000
    assert adwin.estimation == pytest.approx(data.mean(), abs=1e-12)
    assert adwin.state["variance"] == pytest.approx(((data - data.mean()) ** 2).sum(), rel=1e-9)
    sizes = np.array(adwin.state["sizes"])
    assert sizes.sum() == 3000 and np.all(np.diff(sizes) <= 0)  # oldest (largest) first
    assert max(np.bincount(np.log2(sizes).astype(int))) <= 5    # at most max_buckets per size


@pytest.mark.parametrize("spec", ["adwin", "page-hinkley:threshold=5,mode='both'"])
def test_detector_state_round_trip(spec):
    stream = np.r_[np.random.default_rng(4).normal(0, 1, 700), np.random.default_rng(5).normal(3, 1, 300)]
    reference = detections(make_detector(spec), stream)
    first = make_detector(spec)
    head = detections(first, stream[:500])
    second = make_detector(spec)
    second.load_state_dict(json.loads(json.dumps(first.state_dict())))
    tail = [i + 500 for i in detections(second, stream[500:])]
    assert head + tail == reference and reference


def test_detector_snapshot_of_another_detector_or_other_hyperparameters_is_refused():
    adwin = ADWIN(delta=0.01)
    detections(adwin, np.random.default_rng(6).normal(0, 1, 100))
    with pytest.raises(ValueError, match="snapshot is of detector 'adwin'"):
        PageHinkley().load_state_dict(adwin.state_dict())
    with pytest.raises(ValueError, match="hyperparameters"):
        ADWIN(delta=0.02).load_state_dict(adwin.state_dict())
    # one snapshot implementation for learners and detectors
    assert ADWIN.load_state_dict is PageHinkley.load_state_dict is learners.Learner.load_state_dict


def test_detector_errors():
    with pytest.raises(ValueError, match="'delta' must be a real number in \\(0, 1\\), got 0"):
        ADWIN(delta=0)
    with pytest.raises(ValueError, match="'threshold'"):
        PageHinkley(threshold=-1)
    with pytest.raises(ValueError, match="must be finite, got nan"):
        ADWIN().update(float("nan"))
    with pytest.raises(KeyError, match="unknown detector 'ddm'; available: adwin, page-hinkley"):
        make_detector("ddm")
