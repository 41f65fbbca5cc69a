"""The claims report as Markdown, HTML and a LaTeX summary table (rule evaluate_claims).

The report is a list of blocks (heading, paragraph, table); each table is a pandas DataFrame
of formatted cells that pandas renders (Markdown through tabulate, HTML, LaTeX through its
Styler), so no renderer is written here by hand and the three outputs cannot disagree.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

import a2.experiments.power as pw
from a2.experiments import claims_spec
from a2.experiments.aggregate_view import caveat, degenerate
from a2.experiments.claims import CONTRADICTS, SUPPORTS, UNCLEAR, ClaimResult, Result, Rules, evaluate
from a2.experiments.learners import exact_interval, judged_epochs, learner_frame, learner_table
from a2.experiments.spec import load

SCALE_CAVEATS = {
    "smoke": "The smoke scale trains a few episodes to test the pipeline; its verdicts say nothing about "
             "learning, nor whether the paper is right.",
    "quick": "The quick scale trains GridDoorKey15 (Fig. 4a) for the paper's first 12 epochs and every other "
             "run at a tiny budget. Fig. 4a's verdicts say what 12 epochs show: AD is still rising there while "
             "ADAE has converged, so checks of final success compare a rising curve with a plateau. The other "
             "panels learn nothing at this budget.",
    "early": "The early scale trains the paper's epoch but only the first few (2-5); its verdicts say what "
             "early learning shows, not the paper's full curves.",
}
"""What a verdict at each small scale can and cannot say (the paper scale needs no caveat)."""

CHECK_COLUMNS = ["check", "scope", "statistic", "design", "estimate", "95% CI", "interval",
                 "exact one-sided p (test, arrangements)", "smallest p", "detectable", "seeds to decide",
                 "verdict", "note"]


def signed(x: float | None) -> str:
    """An estimate with its sign, three decimals; '-' for none."""
    return "-" if x is None or math.isnan(x) else f"{x:+.3f}"


def seed_note(seeds: tuple[int, int], n_seeds: int) -> str:
    """'3 seeds per curve' or '3-5 seeds per curve' when a check had fewer than the scale's seeds."""
    lo, hi = seeds
    if not 0 < lo < n_seeds:
        return ""
    count = f"{lo}" if lo == hi else f"{lo}-{hi}"
    return f"{count} seed{'' if count == '1' else 's'} per curve"


def fewer(c: ClaimResult, n_seeds: int) -> str:
    """'*' when some check of the claim had fewer seeds than the scale's (the checks that say so)."""
    return "*" if any(seed_note(r.seeds, n_seeds) for r in c.checks) else ""


def check_row(r: Result, n_seeds: int) -> dict[str, str]:
    """One check as formatted cells."""
    ci = "-" if math.isnan(r.low) else f"[{r.low:+.3f}, {r.high:+.3f}]"
    note = "; ".join(x for x in (r.note, seed_note(r.seeds, n_seeds)) if x)
    estimate = f"{r.estimate:.2f}" if r.spec.test == "spread" and not math.isnan(r.estimate) else signed(r.estimate)
    smallest = "-" if r.min_p is None else f"{r.min_p:.3f}"
    cells = (r.spec.key, r.spec.scope, r.spec.statistic, r.design or "-", estimate, ci,
             r.interval or "-", r.exact or "-", smallest, r.detectable or "-", r.decide or "-", r.verdict, note)
    return dict(zip(CHECK_COLUMNS, cells))


def decide_line(c: ClaimResult) -> str:
    """What more seeds would decide, over the claim's checks that have an interval or a test."""
    judged = [r for r in c.checks if r.decide]
    if not judged:
        return "No check has the runs to say what more seeds would decide."
    open_ = [r for r in judged if r.verdict == UNCLEAR]
    if not open_:
        return f"Every check with runs is decided ({len(judged)})."
    few = [f"{r.spec.key} at {r.decide.split(' ')[0]}" for r in open_ if not r.decide.startswith("more")]
    never = [r.spec.key for r in open_ if r.decide.startswith("more")]
    parts = []
    if few:
        parts.append("would decide with 80 % at the effect and spread seen: " + ", ".join(few) + " seeds")
    if never:
        parts.append(f"not with {pw.SEEDS_TRIED[-1]} seeds or fewer: " + ", ".join(never))
    return "Undecided checks " + "; ".join(parts) + "."


def summary_frame(claims: list[ClaimResult], n_seeds: int) -> pd.DataFrame:
    """One row per claim: its verdict (* when some check had fewer seeds) and its checks' count."""
    rows = []
    for c in claims:
        v = [r.verdict for r in c.checks]
        rows.append({"claim": c.spec.id, "statement": c.spec.text, "verdict": c.verdict + fewer(c, n_seeds),
                     "checks (supports / contradicts / cannot tell)":
                         f"{v.count(SUPPORTS)} / {v.count(CONTRADICTS)} / {v.count(UNCLEAR)}"})
    return pd.DataFrame(rows)


def aggregate_frame(agg: pd.DataFrame) -> pd.DataFrame:
    """The aggregate view's table (``aggregate_view``) as formatted cells."""
    flat = degenerate(agg["low"], agg["high"])
    view = agg.assign(estimate=agg["estimate"].map(lambda x: f"{x:.3f}"),
                      ci=[f"[{lo:.3f}, {hi:.3f}]" + (" degenerate" if f else "")
                          for lo, hi, f in zip(agg["low"], agg["high"], flat)])
    return view[["statistic", "metric", "scores", "compared", "scope", "runs", "estimate", "ci"]].rename(
        columns={"ci": "95% CI (stratified bootstrap)"}).astype(str)


@dataclass
class Report:
    """The whole report as blocks (``blocks``), rendered three ways from the same tables."""

    claims: list[ClaimResult]
    scale: str
    n_seeds: int
    cfg: dict[str, Any]
    """final_epochs, bootstrap_samples, min_effect, equivalence_margin: the settings it states."""
    aggregate: pd.DataFrame
    learners: pd.DataFrame | None = None
    """``learners.learner_table``: the seeds of each Fig. 4 variant that learn at all; None: no section."""
    judged: str = ""
    """``learners.judged_epochs``: the share of the paper's curves this scale trains ('' for all of them)."""

    def title(self) -> str:
        """The first line: the scale, and what share of the paper's curves its verdicts judge."""
        if self.judged:
            return f"Claims of the paper, judged on {self.judged}, not the paper's curves (`{self.scale}` scale)"
        return f"Claims of the paper, checked at the `{self.scale}` scale"

    def learner_blocks(self) -> list[tuple[str, object]]:
        """How many seeds of each variant learn at all, with exact intervals."""
        if self.learners is None:
            return []
        n = self.n_seeds
        none_high, all_low = exact_interval(0, n)[1], exact_interval(n, n)[0]
        text = ("A seed learns when its test success reaches the learning threshold "
                f"({self.cfg['min_effect']:g}, the level below which a check cannot tell) in at least one "
                "epoch; a mean over seeds that either learn or never start mixes two outcomes, so they are "
                "counted here, per Fig. 4 panel and variant. The interval is the exact (Clopper-Pearson) 95 % "
                f"interval of the share: with {n} seeds, 0 of {n} leaves a true share up to {none_high:.2f} "
                f"possible and {n} of {n} one down to {all_low:.2f}.")
        table = learner_frame(self.learners) if len(self.learners) else None
        return [("h2", "Seeds that learn at all"), ("p", text),
                ("table", table) if table is not None else ("p", "No Fig. 4 panel has runs yet.")]

    def intro(self) -> list[tuple[str, object]]:
        """The title and how every number and verdict below was made."""
        c = self.cfg
        return [
            ("h1", self.title()),
            ("p", f"Seeds per curve: {self.n_seeds}; a check computed from fewer says so in its note, and a claim "
                  "with such checks is marked * in the summary. Metrics per seed: final = mean test success over "
                  f"the last {c['final_epochs']} epochs (all of them where a curve has fewer); AUC = normalised "
                  "area under the success curve (0-1); "
                  "spread = mean distance of a seed's curve from the other seeds' mean curve over the panel's learning epochs."),
            ("p", "How a check is computed (docs/method.md section 10). Variants of one panel share their seeds: "
                  "seed s gives each variant the same initial network weights and the same test layouts (a test "
                  "checks this), so differences are taken seed by seed (paired: t interval on the per-seed "
                  "differences and the exact sign-flip test over all 2^n sign patterns). Variants with unequal "
                  "seed sets are compared as independent groups (Welch t interval; exact relabelling test for two "
                  "groups). A check over several panels adds their contrasts as independent (Satterthwaite t "
                  "interval, no exact test). A spread check (C10) compares the standard deviations across seeds "
                  "of two variants by an exact permutation test of their variance ratio (the two runs of a seed "
                  "swap labels). Nothing is resampled, so no check's numbers depend on runs it does not read."),
            ("p", "Verdict rules. A directional check supports the claim when its whole 95 % CI is above 0, the "
                  f"estimate is at least {c['min_effect']:g} and the exact test (where the design has one) gives "
                  "p <= 0.05; it contradicts in the mirror case and cannot tell otherwise. A 'changes little' check "
                  f"is three-valued: it supports when its whole CI lies within +-{c['equivalence_margin']:g} and "
                  "the directional rule finds no effect either way; it contradicts ('changes') when the directional "
                  "rule finds an effect, whatever its size, or the CI lies wholly outside the margin; so one effect "
                  "can never count both as real (C8) and as little (C7). A spread check supports when its "
                  "permutation test gives p <= 0.05 in the claim's direction and contradicts in the other. Checks "
                  f"where no compared curve reaches {c['min_effect']:g} cannot tell (nothing learned). A claim is "
                  "supported when at least half of its checks support and none contradicts, contradicted in the "
                  "mirror case, and undecided otherwise."),
            ("p", "What a check could find, by simulation of its own design (a2/experiments/power.py: its panels, "
                  f"pairing, seeds and observed spread, normal noise, {pw.SIMS} data sets judged by the rules above). "
                  "'smallest p' is the least p-value its exact test can give: a paired design needs 5 seeds "
                  "(1/32 = 0.031; 4 give 1/16), and unpaired 2 against 3 seeds can never reach 0.05 (1/10), so "
                  "such a check can never support or contradict. With 5 pairs the sign-flip test reaches 0.031 "
                  "only when all five seeds agree in sign. 'detectable' is the true effect the whole rule finds "
                  "with 80 % probability (for a 'changes little' check, the margin it would confirm with 80 % if "
                  "the true difference were 0; for a spread check, the ratio of standard deviations). 'seeds to "
                  f"decide' is the fewest seeds per variant (paired; of {', '.join(map(str, pw.SEEDS_TRIED))}) at which the check "
                  "would reach a verdict with 80 % probability if the effect and spread it saw were the truth."),
            *([("p", SCALE_CAVEATS[self.scale])] if self.scale in SCALE_CAVEATS else []),
        ]

    def blocks(self) -> list[tuple[str, object]]:
        """Headings, paragraphs and tables in order: the summary, the aggregate view, each claim."""
        paper = [c for c in self.claims if c.spec.source == "paper"]
        ours = [c for c in self.claims if c.spec.source != "paper"]
        out = self.intro() + [("h2", "Summary"), ("table", summary_frame(paper, self.n_seeds))]
        if ours:
            out += [("h2", "Findings of this reproduction (not claims of the paper)"),
                    ("table", summary_frame(ours, self.n_seeds))]
        out += self.learner_blocks()
        warning = caveat(self.aggregate)
        out += [("h2", "Aggregate view"),
                ("p", "rliable's interquartile mean (IQM) and probability of improvement (the chance that a run of "
                      "the first variant beats a run of the second, ties counted half), per Fig. 4 panel with runs of "
                      "every variant and over all of them, with stratified-bootstrap 95 % intervals "
                      f"({self.cfg['bootstrap_samples']} resamples, one random stream per row). As rliable does, "
                      "the IQM pools scores normalised per task: each run's AUC and final success divided by the "
                      "scripted solver's success on its task (scores '/ solver'; 'raw' where a task has no ceiling "
                      "file), so that a task whose solver reaches 0.73 weighs as much as one at 0.98; the "
                      "probability of improvement compares runs within a task and needs no normalisation. An "
                      "interval marked degenerate has zero width: every resample gave the same value (P = 1 when "
                      "every run of one variant beats every run of the other), which says nothing of its "
                      f"uncertainty. {warning[0].upper() + warning[1:]}. Figure: figures/{self.scale}/aggregate.png.")]
        out += [("table", aggregate_frame(self.aggregate))] if len(self.aggregate) else \
            [("p", "No panel has runs of every variant yet.")]
        for c in self.claims:
            out += [("h2", f"{c.spec.id}: {c.spec.text}"),
                    ("p", f"Tested by: {c.spec.tested_by}. Verdict: {c.verdict}. {decide_line(c)}")]
            out += [("p", f"Caveat: {c.spec.caveat}")] if c.spec.caveat else []
            rows = [check_row(r, self.n_seeds) for r in c.checks] or \
                [dict.fromkeys(CHECK_COLUMNS, "-") | {"note": "the figure declaration has no panels for this claim",
                                                      "verdict": UNCLEAR}]
            out.append(("table", pd.DataFrame(rows, columns=CHECK_COLUMNS)))
        return out

    def markdown(self) -> str:
        """claims.md: tables through tabulate."""
        parts = []
        for kind, body in self.blocks():
            if kind == "table":
                parts.append(body.to_markdown(index=False, disable_numparse=True))
            else:
                parts.append({"h1": "# ", "h2": "## ", "p": ""}[kind] + str(body))
        return "\n\n".join(parts) + "\n"

    def html(self, title: str) -> str:
        """claims.html, one self-contained page (the Snakemake report embeds it)."""
        body = []
        for kind, content in self.blocks():
            if kind == "table":
                body.append(content.to_html(index=False, escape=True, border=0))
            else:
                tag = {"h1": "h1", "h2": "h2", "p": "p"}[kind]
                body.append(f"<{tag}>{html.escape(str(content))}</{tag}>")
        style = ("body{font-family:sans-serif;max-width:80em;margin:auto}table{border-collapse:collapse}"
                 "td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}")
        return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
                f"<style>{style}</style></head><body>{''.join(body)}</body></html>\n")

    def latex(self) -> str:
        """The paper claims' summary as a complete tabular for the results sheet."""
        frame = summary_frame([c for c in self.claims if c.spec.source == "paper"], self.n_seeds)
        frame.columns = ["claim", "statement (our wording)", "verdict", "checks s/c/?"]
        frame["checks s/c/?"] = frame["checks s/c/?"].str.replace(" / ", "/")
        styler = frame.style.hide(axis="index").format(escape="latex").format_index(escape="latex", axis=1)
        return styler.to_latex(column_format=r"l>{\raggedright\arraybackslash}p{0.58\textwidth}ll", hrules=True)


def claims_report(spec_path: str | Path, claims_path: str | Path, per_seed: str | Path, aggregate: str | Path,
                  scale: str, n_seeds: int, cfg: dict[str, Any]) -> Report:
    """What rule evaluate_claims runs: every claim of ``claims_path`` evaluated on the per-seed
    metrics, with the aggregate view's table, as a ``Report`` to write three ways."""
    spec = load(spec_path)
    claims, decl = claims_spec.load(spec, claims_path)
    seeds = pd.read_csv(per_seed)
    results = evaluate(claims, seeds, Rules(float(cfg["min_effect"]), float(cfg["equivalence_margin"])))
    learners = learner_table(spec, decl, seeds, float(cfg["min_effect"]))
    titles = {t: spec.tasks[t]["title"] for t in spec.tasks}
    judged = judged_epochs(scale, list(dict.fromkeys(seeds["task"])), titles)
    return Report(results, scale, int(n_seeds), cfg, pd.read_csv(aggregate), learners, judged)
