"""a2.experiments.smallsample: the t distribution against the tables, and exact tests that
enumerate every arrangement of 3-5 seeds."""

import numpy as np
import pytest

import a2.experiments.smallsample as ss


def test_t_distribution_matches_the_tables():
    np.testing.assert_allclose(ss.t_quantile(0.975, [1, 2, 4, 30]), [12.7062, 4.3027, 2.7764, 2.0423], atol=1e-4)
    assert float(ss.t_quantile(0.8, 4)) == pytest.approx(0.9410, abs=1e-4)
    np.testing.assert_allclose(ss.t_cdf(ss.t_quantile([0.1, 0.6, 0.99], 2.6), 2.6), [0.1, 0.6, 0.99])


def test_exact_tests_enumerate_every_arrangement():
    pg, pl = ss.signflip_p(np.array([0.1, 0.2, 0.3, 0.4, 0.5]))
    assert (pg, pl) == (1 / 32, 1.0)
    assert ss.paired([0.1, 0.2, -0.05]).min_p == 1 / 8  # 3 paired seeds can never reach 0.05
    pg, _, smallest = ss.relabel_p(np.array([0.9, 0.8, 0.85]), np.array([0.1, 0.2, 0.3, 0.25, 0.15]))
    assert smallest == 1 / 56 and pg == 1 / 56
