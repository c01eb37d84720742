"""mic.stats (core/stats) against an independent reference: scipy.stats
(Debian's python3-scipy). McNemar is compared exactly with binomtest; the
percentile bootstrap cannot match scipy's draw for draw (other generators),
so its intervals are compared within a fraction of their width, and the
coverage of the by-scan interval is checked on simulated clustered data.
Holm is written out here from its definition."""
import random

import numpy as np
import pytest
import scipy.stats

import mic

st = mic.stats


@pytest.mark.parametrize("b,c", [(0, 0), (0, 1), (1, 4), (16, 10), (3, 3), (40, 61), (250, 300), (700, 650)])
def test_mcnemar_equals_the_exact_binomial_test(b, c):
    expected = 1.0 if b + c == 0 else scipy.stats.binomtest(b, b + c, 0.5).pvalue
    assert st.mcnemar_exact_p(b, c) == pytest.approx(expected, rel=1e-9, abs=1e-15)


def holm_reference(p):
    m = len(p)
    order = sorted(range(m), key=lambda i: p[i])
    out, running = [0.0] * m, 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out


def test_holm_matches_its_definition_and_rejects_what_bonferroni_does():
    rng = random.Random(3)
    for _ in range(50):
        p = [rng.random() ** 3 for _ in range(rng.randint(1, 30))]
        adjusted = st.holm_adjust(p)
        assert adjusted == pytest.approx(holm_reference(p))
        # Holm is uniformly more powerful than Bonferroni.
        for q, a in zip(p, adjusted):
            assert a <= min(1.0, q * len(p)) + 1e-15


def test_quantile_is_numpys_linear_interpolation():
    values = [random.Random(1).gauss(0, 1) for _ in range(101)]
    for q in (0.025, 0.5, 0.975):
        assert st.quantile(values, q) == pytest.approx(float(np.percentile(values, 100 * q)))


def test_episode_bootstrap_agrees_with_scipy_percentile_interval():
    rng = np.random.default_rng(7)
    successes = (rng.random(1384) < 0.09).astype(float) * 100  # SR 9 % on val_seen's size
    spl = successes * rng.random(1384)
    ours = st.bootstrap_means([list(successes), list(spl)], resamples=4000, seed=1, by_scan=False)
    for column, (lo, hi) in zip((successes, spl), ours):
        ref = scipy.stats.bootstrap((column,), np.mean, n_resamples=4000, method="percentile", random_state=2)
        width = ref.confidence_interval.high - ref.confidence_interval.low
        assert abs(lo - ref.confidence_interval.low) < 0.1 * width
        assert abs(hi - ref.confidence_interval.high) < 0.1 * width
        assert lo < column.mean() < hi


def test_scan_bootstrap_agrees_with_scipy_on_cluster_sums():
    # The cluster bootstrap is scipy's paired bootstrap of the ratio
    # sum(values) / sum(sizes) over scans.
    rng = np.random.default_rng(11)
    scans, values = [], []
    for s in range(60):
        p = rng.beta(1, 8)  # houses differ: episodes of one scan are correlated
        for _ in range(rng.integers(5, 40)):
            scans.append(f"scan{s}")
            values.append(100.0 * (rng.random() < p))
    (lo, hi), = st.bootstrap_means([values], scans, resamples=4000, seed=5)
    names = sorted(set(scans))
    sums = np.array([sum(v for v, s in zip(values, scans) if s == n) for n in names])
    sizes = np.array([sum(1 for s in scans if s == n) for n in names], dtype=float)
    ref = scipy.stats.bootstrap((sums, sizes), lambda a, b: a.sum() / b.sum(), paired=True, vectorized=False,
                                n_resamples=4000, method="percentile", random_state=6)
    width = ref.confidence_interval.high - ref.confidence_interval.low
    assert abs(lo - ref.confidence_interval.low) < 0.1 * width
    assert abs(hi - ref.confidence_interval.high) < 0.1 * width
    # Wider than the episode interval, which ignores the correlation.
    (elo, ehi), = st.bootstrap_means([values], scans, resamples=4000, seed=5, by_scan=False)
    assert hi - lo > 1.2 * (ehi - elo)


def test_scan_interval_covers_the_true_mean_about_95_percent_of_the_time():
    rng = np.random.default_rng(21)
    true_p, covered, trials = 0.2, 0, 200
    for t in range(trials):
        scans, values = [], []
        for s in range(40):
            p = rng.beta(2, 8)  # mean 0.2 over houses
            for _ in range(20):
                scans.append(str(s))
                values.append(100.0 * (rng.random() < p))
        (lo, hi), = st.bootstrap_means([values], scans, resamples=1000, seed=t)
        covered += lo <= 100 * true_p <= hi
    assert 0.89 <= covered / trials <= 0.99, covered


def test_bootstrap_p_of_a_shifted_difference_is_small_and_of_a_null_one_is_not():
    rng = np.random.default_rng(4)
    shifted = list(rng.normal(1.0, 1.0, 300))
    null = list(rng.normal(0.0, 1.0, 300))
    d_shift = [row[0] for row in st.bootstrap_distribution([shifted], by_scan=False, resamples=2000)]
    d_null = [row[0] for row in st.bootstrap_distribution([null], by_scan=False, resamples=2000)]
    assert st.bootstrap_p(d_shift) < 0.01
    # Against the t-test on the same data: both far from significance or both near it.
    t_p = scipy.stats.ttest_1samp(null, 0.0).pvalue
    assert abs(st.bootstrap_p(d_null) - t_p) < 0.1
