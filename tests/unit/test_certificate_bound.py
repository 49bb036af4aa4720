"""The Clopper-Pearson bound of the certificates, against what it must be."""

import math

import numpy as np
import pytest

from prescribed.study.certificate import failure_upper_bound


@pytest.mark.parametrize("runs", [1, 10, 1000, 10_000])
def test_no_failure_gives_the_closed_form_bound(runs):
    # P(no failure in n runs | p) = (1 − p)^n = 0.05 at the bound
    assert failure_upper_bound(0, runs) == pytest.approx(1 - 0.05 ** (1 / runs), rel=1e-12)


@pytest.mark.parametrize(("failures", "runs"), [(1, 10), (5, 100), (169, 1000), (831, 1000)])
def test_the_bound_leaves_five_percent_of_binomial_mass_at_or_below_the_count(failures, runs):
    p = failure_upper_bound(failures, runs)
    k = np.arange(failures + 1)
    log_pmf = [
        math.lgamma(runs + 1)
        - math.lgamma(i + 1)
        - math.lgamma(runs - i + 1)
        + i * math.log(p)
        + (runs - i) * math.log1p(-p)
        for i in k
    ]
    assert sum(math.exp(v) for v in log_pmf) == pytest.approx(0.05, rel=1e-9)


def test_edges():
    assert failure_upper_bound(3, 3) == 1.0
    assert math.isnan(failure_upper_bound(0, 0))
    assert failure_upper_bound(2, 50) > failure_upper_bound(1, 50) > failure_upper_bound(0, 50)
