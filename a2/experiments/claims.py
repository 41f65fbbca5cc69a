"""The claims' checks (rule evaluate_claims): every check of config/claims.yaml evaluated on
the per-seed metrics (``stats``), with a verdict at the scale that was run.

How a check is computed (docs/method.md section 10). Variants of one panel share seeds: seed
s gives each of them the same initial network weights and the same test layouts
(tests/experiments/test_claims.py), so a within-panel contrast is taken seed by seed when its
variants have the same seeds (paired: t interval on the differences, df n - 1, and the exact
sign-flip test over all 2^n patterns); with unequal seed sets the groups are independent
samples (Welch t interval; exact relabelling test when two groups are compared). A check
spanning panels (C3, C4) adds independent panel contrasts (Satterthwaite t interval; no exact
test exists for 'equal gains'). No resampling: a check's numbers depend on its own runs only.

Verdicts. Directional check ('greater'): supports when the 95 % interval lies above 0, the
estimate is at least ``min_effect`` and the exact test, where the design has one, gives
p <= 0.05 in the claim's direction; contradicts in the mirror case; otherwise cannot tell.
'Changes little' check ('small'): supports when the whole interval lies within
+-``equivalence_margin`` (two one-sided tests at 2.5 %), contradicts when it lies wholly
outside. A check whose curves all stay below ``min_effect`` (final and AUC) cannot tell:
nothing learned. A claim supports when at least half of its checks support and none
contradicts, contradicts in the mirror case, and cannot tell otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

import a2.experiments.smallsample as ss
from a2.experiments.claims_spec import CheckSpec, ClaimSpec, Contrast

SUPPORTS, CONTRADICTS, UNCLEAR = "supports", "contradicts", "cannot tell"


@dataclass(frozen=True)
class Rules:
    """The verdict thresholds (config keys min_effect and equivalence_margin)."""

    min_effect: float
    margin: float


@dataclass
class Result:
    """A check's numbers and verdict, with how they were computed."""

    spec: CheckSpec
    verdict: str = UNCLEAR
    estimate: float = math.nan
    low: float = math.nan
    high: float = math.nan
    p: float | None = None
    """Exact one-sided p-value in the estimate's direction (directional checks with an exact test)."""
    design: str = ""
    interval: str = ""
    exact: str = ""
    detectable: str = ""
    note: str = ""
    seeds: tuple[int, int] = (0, 0)
    """Fewest and most seeds among the check's curves (a partial panel may mix 3 and 5)."""


@dataclass
class ClaimResult:
    """A claim's checks and the verdict they add up to (``claim_verdict``)."""

    spec: ClaimSpec
    checks: list[Result] = field(default_factory=list)
    verdict: str = UNCLEAR


class Table:
    """Per-seed metrics by (panel, variant), indexed by seed."""

    def __init__(self, per_seed: pd.DataFrame) -> None:
        self.df = per_seed

    def values(self, panel: str, variant: str, metric: str) -> pd.Series:
        """The variant's per-seed values of ``metric`` in ``panel``, indexed by seed (NaN left out)."""
        sel = self.df[(self.df["panel"] == panel) & (self.df["variant"] == variant)]
        return sel.set_index("seed")[metric].dropna().astype(float)

    def mean(self, panel: str, variant: str, metric: str) -> float:
        """Their mean across seeds."""
        return float(self.values(panel, variant, metric).mean())


def with_strongest(c: Contrast, table: Table, metric: str) -> Contrast:
    """``minus: strongest`` resolved to the other variant with the highest mean (its runs present)."""
    if not c.strongest:
        return c
    present = [v for v in c.minus if len(table.values(c.panel, v, metric))]
    best = max(present, key=lambda v: table.mean(c.panel, v, metric)) if present else c.minus[0]
    return Contrast(c.panel, c.plus, (best,))


def part_interval(c: Contrast, table: Table, metric: str) -> tuple[ss.Interval | None, str]:
    """The contrast's interval, paired when its variants share their seeds; (None, why) if none."""
    groups = [(v, 1.0 / len(c.plus)) for v in c.plus] + [(v, -1.0 / len(c.minus)) for v in c.minus]
    series = [table.values(c.panel, v, metric) for v, _ in groups]
    if min(len(s) for s in series) < 2:
        return None, "1 seed: no spread to judge by"
    if all(set(s.index) == set(series[0].index) for s in series):
        seeds = sorted(series[0].index)
        d = sum(w * s.loc[seeds].to_numpy() for (_, w), s in zip(groups, series))
        return ss.paired(d), f"paired, {len(seeds)} seeds"
    iv = ss.unpaired([s.to_numpy() for s in series], [w for _, w in groups])
    return iv, "unpaired, " + " + ".join(str(len(s)) for s in series) + " seeds"


def check_interval(spec: CheckSpec, table: Table) -> tuple[ss.Interval | None, str]:
    """One part: its interval; several panels: their independent sum (Satterthwaite)."""
    parts = [(w, part_interval(c, table, spec.metric)) for w, c in spec.parts]
    missing = [design for _, (iv, design) in parts if iv is None]
    if missing:
        return None, missing[0]
    if len(parts) == 1:
        return parts[0][1]
    designs = sorted({design for _, (_, design) in parts})
    combined = ss.combined([iv for _, (iv, _) in parts], [w for w, _ in parts])
    return combined, f"{len(parts)} panels, " + "; ".join(designs) + (" each" if len(designs) == 1 else "")


def supports_greater(low: ArrayLike, estimate: ArrayLike, p: ArrayLike | None, min_effect: float) -> np.ndarray:
    """The directional rule, elementwise (the simulation test applies it to many data sets at once):
    interval above 0, estimate at least ``min_effect``, exact p <= ALPHA where there is a test."""
    p_ok = True if p is None else np.asarray(p) <= ss.ALPHA
    return (np.asarray(low) > 0) & (np.asarray(estimate) >= min_effect) & p_ok


def supports_small(low: ArrayLike, high: ArrayLike, margin: float) -> np.ndarray:
    """The 'changes little' rule, elementwise: the whole interval within +-margin."""
    return (np.asarray(low) > -margin) & (np.asarray(high) < margin)


def judge_greater(iv: ss.Interval, rules: Rules) -> tuple[str, str]:
    """Verdict and note of a directional check (the interval, the effect size, the exact test)."""
    if supports_greater(iv.low, iv.estimate, iv.p_greater, rules.min_effect):
        return SUPPORTS, ""
    if supports_greater(-iv.high, -iv.estimate, iv.p_less, rules.min_effect):
        return CONTRADICTS, ""
    if iv.low <= 0 <= iv.high:
        return UNCLEAR, "CI includes 0"
    if abs(iv.estimate) < rules.min_effect:
        return UNCLEAR, f"effect below {rules.min_effect:g}"
    if iv.min_p is not None and iv.min_p > ss.ALPHA:
        return UNCLEAR, f"too few seeds for the exact test (its smallest p is {iv.min_p:.3f})"
    return UNCLEAR, f"exact test p = {(iv.p_greater if iv.estimate > 0 else iv.p_less):.3f} > {ss.ALPHA:g}"


def judge_small(iv: ss.Interval, rules: Rules) -> tuple[str, str]:
    """Verdict and note of a 'changes little' check (its interval against +-margin)."""
    m = rules.margin
    if supports_small(iv.low, iv.high, m):
        return SUPPORTS, ""
    if iv.low > m or iv.high < -m:
        return CONTRADICTS, ""
    return UNCLEAR, f"CI reaches past +-{m:g}"


def describe(res: Result, iv: ss.Interval, rules: Rules) -> None:
    """Fill in how the interval and the test were computed and what the check could detect."""
    kind = "t" if res.design.startswith("paired") else "Welch t" if res.design.startswith("unpaired") \
        else "Satterthwaite t"
    res.interval = f"{kind}, df {iv.df:.3g}"
    if res.spec.test == "small":
        res.detectable = f"+-{ss.detectable(iv.se, iv.df, True):.3f}"
        return
    if iv.p_greater is not None and iv.p_less is not None and iv.min_p is not None:
        up = iv.estimate >= 0
        res.p = iv.p_greater if up else iv.p_less
        name = "sign-flip" if res.design.startswith("paired") else "relabelling"
        res.exact = f"{res.p:.3f} ({'>' if up else '<'} 0; {name}, {round(1 / iv.min_p)})"
    if iv.min_p is not None and iv.min_p > ss.ALPHA:
        res.detectable = "none (too few seeds)"
    else:
        res.detectable = f"{max(rules.min_effect, ss.detectable(iv.se, iv.df, False)):.3f}"


def evaluate_check(spec: CheckSpec, table: Table, rules: Rules) -> Result:
    """Numbers and verdict of one check."""
    declared = spec
    spec = CheckSpec(spec.key, spec.claim, spec.scope, spec.statistic, spec.metric, spec.test,
                     tuple((w, with_strongest(c, table, spec.metric)) for w, c in spec.parts))
    res = Result(declared)
    absent = [f"{pa}/{va}" for pa, va in declared.groups() if not len(table.values(pa, va, "auc"))]
    if absent:
        res.note = "no runs for " + ", ".join(absent)
        return res
    counts = [len(table.values(pa, va, "auc")) for pa, va in spec.groups()]
    res.seeds = (min(counts), max(counts))
    iv, res.design = check_interval(spec, table)
    if iv is None:  # too few seeds for an interval: the point estimate alone, and no verdict
        res.note, res.design = res.design, ""
        res.estimate = sum(w * (sum(table.mean(c.panel, v, spec.metric) for v in c.plus) / len(c.plus)
                                - sum(table.mean(c.panel, v, spec.metric) for v in c.minus) / len(c.minus))
                           for w, c in spec.parts)
        return res
    res.estimate, res.low, res.high = iv.estimate, iv.low, iv.high
    describe(res, iv, rules)
    learned = max(max(table.mean(pa, va, "final"), table.mean(pa, va, "auc")) for pa, va in spec.groups())
    if learned < rules.min_effect:
        res.note = "nothing learned at this scale"
    else:
        res.verdict, res.note = (judge_greater if spec.test == "greater" else judge_small)(iv, rules)
    chosen = [c.minus[0] for (_, c), (_, d) in zip(spec.parts, declared.parts) if d.strongest]
    if chosen:
        res.note = "; ".join(x for x in (res.note, "strongest other: " + ", ".join(chosen)) if x)
    return res


def claim_verdict(verdicts: list[str]) -> str:
    """At least half of the checks one way and none the other way; else cannot tell."""
    if not verdicts:
        return UNCLEAR
    s, c = verdicts.count(SUPPORTS), verdicts.count(CONTRADICTS)
    half = math.ceil(len(verdicts) / 2)
    if s >= half and c == 0:
        return SUPPORTS
    if c >= half and s == 0:
        return CONTRADICTS
    return UNCLEAR


def evaluate(claims: list[ClaimSpec], per_seed: pd.DataFrame, rules: Rules) -> list[ClaimResult]:
    """Every claim with its checks' results and its verdict."""
    table = Table(per_seed)
    out = []
    for c in claims:
        checks = [evaluate_check(ch, table, rules) for ch in c.checks]
        out.append(ClaimResult(c, checks, claim_verdict([r.verdict for r in checks])))
    return out
