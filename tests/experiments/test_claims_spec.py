"""a2.experiments.claims_spec: config/claims.yaml declared once, expanded over the figures."""

import pytest

from a2.experiments import claims_spec


def test_claims_are_declared_once_and_expand_over_the_figures(spec):
    claim_specs, agg = claims_spec.load(spec)
    keys = [ch.key for c in claim_specs for ch in c.checks]
    assert len(keys) == len(set(keys))
    assert [c.id for c in claim_specs] == [f"C{i}" for i in range(1, 11)] + ["F1"]
    assert {c.id for c in claim_specs if c.source == "ours"} == {"F1"}
    c7 = next(c for c in claim_specs if c.id == "C7")
    assert all("0.1" not in ch.statistic and ch.test == "small" for ch in c7.checks)  # C8's value is exempt
    assert {ch.key for ch in c7.checks} >= {"C7.fig3d.tau0.5", "C7.fig3d.tau1"}
    c3 = next(c for c in claim_specs if c.id == "C3").checks[0]
    assert sum(w for w, _ in c3.parts) == pytest.approx(0.0)  # robot average minus grid average
    assert agg["pairs"] == [["AD", "vanilla"], ["ADAE", "AD"]]
