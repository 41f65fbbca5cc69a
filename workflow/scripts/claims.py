"""The claims report (rule claims): each claim the paper makes (docs/method.md; paper sections V-B and V-C), the numbers that test it,
and a verdict at the scale that was run.

Every claim becomes one or more checks. A check is a statistic of per-seed metrics
(final success or AUC, see stats.py), e.g. "mean AUC of AD minus mean AUC of vanilla".
Its 95 % CI comes from a percentile bootstrap that resamples the seeds of every
(panel, variant) group independently. Verdict of a check:

* directional check ("A beats B"): supports when the CI lies above 0 and the estimate is
  at least ``min_effect``; contradicts when the CI lies below 0 and the estimate is at most
  ``-min_effect``; otherwise cannot tell.
* "changes little" check: supports when the whole CI lies below ``equivalence_margin``;
  contradicts when the whole CI lies above it; otherwise cannot tell.
* any check whose groups all stay below ``min_effect`` in both final success and AUC is
  "cannot tell (nothing learned at this scale)": no learning means no evidence either way.

Verdict of a claim: supports when at least half of its checks support and none
contradicts; contradicts when at least half contradict and none supports; otherwise
cannot tell.
"""


import html
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import figspec  # noqa: E402
from resample import seed_resamples  # noqa: E402
from scriptlog import open_log  # noqa: E402

SUPPORTS, CONTRADICTS, UNCLEAR = "supports", "contradicts", "cannot tell"


@dataclass
class Check:
    scope: str
    statistic: str
    kind: str  # "greater" or "small"
    fn: Callable  # fn(get) -> value; get(panel_id, variant_id, metric, agg)
    groups: list[tuple[str, str]]
    estimate: float = math.nan
    ci: tuple[float, float] = (math.nan, math.nan)
    verdict: str = UNCLEAR
    note: str = ""
    seeds: tuple[int, int] = (0, 0)
    """Fewest and most seeds among the check's curves (a partial panel may mix 3 and 5)."""


@dataclass
class Claim:
    id: str
    text: str
    test: str
    checks: list[Check] = field(default_factory=list)
    verdict: str = UNCLEAR
    caveat: str = ""
    """What a reader must know before comparing this verdict with the paper."""


class Data:
    """Observed and bootstrapped group statistics from the per-seed table."""

    def __init__(self, per_seed: pd.DataFrame, n_boot: int, seed: int):
        self.df = per_seed
        self.n_boot = n_boot
        self.rng = np.random.default_rng(seed)
        self._boot: dict = {}

    def values(self, panel, variant, metric):
        sel = self.df[(self.df["panel"] == panel) & (self.df["variant"] == variant)]
        return sel[metric].to_numpy(dtype=float)

    def has(self, panel, variant):
        return len(self.values(panel, variant, "auc")) > 0

    def observed(self, panel, variant, metric, agg="mean"):
        x = self.values(panel, variant, metric)
        return _agg(x[None, :], agg)[0]

    def boot(self, panel, variant, metric, agg="mean"):
        key = (panel, variant, metric, agg)
        if key not in self._boot:
            x = self.values(panel, variant, metric)
            self._boot[key] = _agg(x[seed_resamples(len(x), self.n_boot, self.rng)], agg)
        return self._boot[key]


def _agg(x: np.ndarray, agg: str) -> np.ndarray:
    if agg == "mean":
        return x.mean(axis=1)
    if x.shape[1] < 2:
        return np.zeros(x.shape[0])
    return x.std(axis=1, ddof=1)


def by_name(panel: figspec.Panel, name: str) -> str:
    return next(v.id for v in panel.variants if v.name == name)


RELEASE_VANILLA = ("The 2021 release's DQN trainer demonstrated the last int(0.75 x 16) = 12 episodes of "
                   "every cycle whatever the AD flag said, so its grid 'vanilla' ran our AD setting (eta 0.75, "
                   "no AE) and the paper's grid vanilla curves are AD curves; our vanilla never demonstrates, "
                   "so a larger AD-vs-vanilla gap on the grid worlds than in the paper is expected here and "
                   "is not evidence against the paper.")


def build_claims(spec: figspec.FigureSpec) -> list[Claim]:
    """Every claim with its checks, from the panels the figure declaration has."""
    by_study = {s: [p for p in spec.panels if p.study == s] for s in ("general", "eta", "tau")}
    return (demonstration_claims(spec, by_study["general"]) + eta_claims(by_study["eta"])
            + tau_claims(by_study["tau"]) + exploration_claims(by_study["general"]))


def _diff(panel, a, b, metric):
    """(statistic, groups): mean metric of variant a minus that of variant b in one panel."""
    return (lambda get: get(panel.id, a, metric) - get(panel.id, b, metric)), [(panel.id, a), (panel.id, b)]


def _gain(p):
    """AUC gain of AD over vanilla in panel p, as a statistic."""
    ad, va = by_name(p, "AD"), by_name(p, "vanilla")
    return lambda get: get(p.id, ad, "auc") - get(p.id, va, "auc")


def demonstration_claims(spec: figspec.FigureSpec, general: list) -> list[Claim]:
    """C1-C4: AD against vanilla in Fig. 4."""
    out = []
    for cid, metric, text, what in (
            ("C1", "auc", "Abstract demonstrations make the agent learn faster than vanilla training.",
             "mean AUC of AD minus mean AUC of vanilla"),
            ("C2", "final", "Abstract demonstrations reach a higher final success rate than vanilla training.",
             "mean final success of AD minus that of vanilla")):
        c = Claim(cid, text, f"per Fig. 4 panel: {what}", caveat=RELEASE_VANILLA)
        for p in general:
            fn, g = _diff(p, by_name(p, "AD"), by_name(p, "vanilla"), metric)
            c.checks.append(Check(f"{p.id} {p.title}", f"{metric}(AD) - {metric}(vanilla)".replace("auc", "AUC"),
                                  "greater", fn, g))
        out.append(c)
    grid = [p for p in general if p.kind == "grid"]
    robot = [p for p in general if p.kind == "robot"]
    c = Claim("C3", "The benefit of abstract demonstrations is clearer on the robot tasks than on the grid worlds.",
              "mean AD-minus-vanilla AUC gain over the robot panels minus that over the grid panels",
              caveat=RELEASE_VANILLA)
    if grid and robot:
        fn = (lambda get: sum(_gain(p)(get) for p in robot) / len(robot)
              - sum(_gain(p)(get) for p in grid) / len(grid))
        groups = [(p.id, by_name(p, n)) for p in grid + robot for n in ("AD", "vanilla")]
        c.checks.append(Check("Fig. 4 robot vs grid panels", "gain(robot) - gain(grid)", "greater", fn, groups))
    out.append(c)
    c = Claim("C4", "The harder the robot task, the larger the gap between AD and vanilla.",
              "per agent: AUC gain on its hardest robot panel minus that on its easiest (declared order)")
    for agent in sorted({p.agent for p in robot}):
        ps = [p for p in robot if p.agent == agent]
        if len(ps) < 2:
            continue
        easy, hard = ps[0], ps[-1]
        fn = (lambda get, e=easy, h=hard: _gain(h)(get) - _gain(e)(get))
        groups = [(p.id, by_name(p, n)) for p in (easy, hard) for n in ("AD", "vanilla")]
        c.checks.append(Check(f"{agent.upper()}: {hard.id} vs {easy.id}",
                              f"gain({spec.tasks[hard.task]['title']}) - gain({spec.tasks[easy.task]['title']})",
                              "greater", fn, groups))
    out.append(c)
    return out


def _etas(p, values):
    return [v.id for v in p.variants if any(abs(v.eta - x) < 1e-9 for x in values)]


def _best_auc(p, ids):
    return lambda get: np.maximum.reduce([get(p.id, v, "auc") for v in ids])


def eta_claims(eta: list) -> list[Claim]:
    """C5-C6: the share of demonstrated episodes (Fig. 3 a-c)."""
    c5 = Claim("C5", "Demonstrating 50 % or 75 % of the episodes works best.",
               "per Fig. 3 a-c panel: best AUC among eta 0.5 / 0.75 minus best among the other eta values")
    c6 = Claim("C6", "Demonstrating every episode (eta = 1) hurts compared with 50-75 %.",
               "per Fig. 3 a-c panel: best AUC among eta 0.5 / 0.75 minus AUC at eta 1.0")
    for p in eta:
        best = _etas(p, [0.5, 0.75])
        rest, full = [v.id for v in p.variants if v.id not in best], _etas(p, [1.0])
        fn = (lambda get, b=_best_auc(p, best), r=_best_auc(p, rest): b(get) - r(get))
        c5.checks.append(Check(f"{p.id} {p.title}", "max AUC(eta 0.5, 0.75) - max AUC(others)", "greater", fn,
                               [(p.id, v) for v in best + rest]))
        if full:
            fn = (lambda get, p=p, b=_best_auc(p, best), f=full[0]: b(get) - get(p.id, f, "auc"))
            c6.checks.append(Check(f"{p.id} {p.title}", "max AUC(eta 0.5, 0.75) - AUC(eta 1)", "greater", fn,
                                   [(p.id, v) for v in best + full]))
    return [c5, c6]


def tau_claims(tau: list) -> list[Claim]:
    """C7-C8: the adaptive-exploration rate (Fig. 3 d-f)."""
    c7 = Claim("C7", "The adaptive-exploration rate tau_S changes little.",
               "per Fig. 3 d-f panel: range (max - min) of mean AUC over the tau_S values, "
               "compared with the equivalence margin")
    for p in tau:
        ids = [v.id for v in p.variants]
        fn = (lambda get, p=p, ids=ids: _best_auc(p, ids)(get)
              - np.minimum.reduce([get(p.id, v, "auc") for v in ids]))
        c7.checks.append(Check(f"{p.id} {p.title}", "range of AUC over tau_S", "small", fn,
                               [(p.id, v) for v in ids]))
    c8 = Claim("C8", "A small tau_S may slow learning on the grid world.",
               "per grid panel of Fig. 3 d-f: mean AUC of the other tau_S values minus AUC at the smallest tau_S")
    for p in [p for p in tau if p.kind == "grid"]:
        vs = sorted(p.variants, key=lambda v: v.tau)
        small, others = vs[0].id, [v.id for v in vs[1:]]
        fn = (lambda get, p=p, small=small, others=others:
              sum(get(p.id, v, "auc") for v in others) / len(others) - get(p.id, small, "auc"))
        c8.checks.append(Check(f"{p.id} {p.title}", f"mean AUC(other tau_S) - AUC(tau_S {vs[0].tau:g})",
                               "greater", fn, [(p.id, v.id) for v in vs]))
    return [c7, c8]


def exploration_claims(general: list) -> list[Claim]:
    """C9-C10: ADAE against AD in Fig. 4."""
    c9 = Claim("C9", "Adaptive exploration adds little final success on top of abstract demonstrations.",
               "per Fig. 4 panel: |final(ADAE) - final(AD)|, compared with the equivalence margin")
    c10 = Claim("C10", "Adaptive exploration makes learning more stable: less spread across seeds.",
                "per Fig. 4 panel: std across seeds of the per-seed AUC, AD minus ADAE")
    for p in general:
        ad, adae = by_name(p, "AD"), by_name(p, "ADAE")
        fn = (lambda get, p=p, ad=ad, adae=adae: np.abs(get(p.id, adae, "final") - get(p.id, ad, "final")))
        c9.checks.append(Check(f"{p.id} {p.title}", "|final(ADAE) - final(AD)|", "small", fn,
                               [(p.id, ad), (p.id, adae)]))
        fn = (lambda get, p=p, ad=ad, adae=adae: get(p.id, ad, "auc", "std") - get(p.id, adae, "auc", "std"))
        c10.checks.append(Check(f"{p.id} {p.title}", "std AUC(AD) - std AUC(ADAE)", "greater", fn,
                                [(p.id, ad), (p.id, adae)]))
    return [c9, c10]


def evaluate(claims: list[Claim], data: Data, min_effect: float, margin: float) -> None:
    for claim in claims:
        for ch in claim.checks:
            absent = [f"{pa}/{va}" for pa, va in ch.groups if not data.has(pa, va)]
            if absent:
                ch.verdict, ch.note = UNCLEAR, "no runs for " + ", ".join(absent)
                continue
            counts = [len(data.values(pa, va, "auc")) for pa, va in ch.groups]
            ch.seeds = (min(counts), max(counts))
            ch.estimate = float(ch.fn(lambda pa, va, m, agg="mean": data.observed(pa, va, m, agg)))
            boot = np.asarray(ch.fn(lambda pa, va, m, agg="mean": data.boot(pa, va, m, agg)), dtype=float)
            lo, hi = np.percentile(boot, [2.5, 97.5])
            ch.ci = (float(lo), float(hi))
            learned = max(max(data.observed(pa, va, "final"), data.observed(pa, va, "auc"))
                          for pa, va in ch.groups)
            if learned < min_effect:
                ch.verdict, ch.note = UNCLEAR, "nothing learned at this scale"
            elif ch.kind == "greater":
                if lo > 0 and ch.estimate >= min_effect:
                    ch.verdict = SUPPORTS
                elif hi < 0 and ch.estimate <= -min_effect:
                    ch.verdict = CONTRADICTS
                else:
                    ch.verdict = UNCLEAR
                    ch.note = "CI includes 0" if lo <= 0 <= hi else f"effect below {min_effect:g}"
            else:
                if hi < margin:
                    ch.verdict = SUPPORTS
                elif lo > margin:
                    ch.verdict = CONTRADICTS
                else:
                    ch.verdict, ch.note = UNCLEAR, f"CI straddles the margin {margin:g}"
            if ch.seeds[0] < 2 and ch.verdict != UNCLEAR:
                ch.verdict, ch.note = UNCLEAR, "one seed: no spread to judge by"
        claim.verdict = claim_verdict([ch.verdict for ch in claim.checks])


def claim_verdict(verdicts: list[str]) -> str:
    if not verdicts:
        return UNCLEAR
    s, c = verdicts.count(SUPPORTS), verdicts.count(CONTRADICTS)
    half = math.ceil(len(verdicts) / 2)
    if s >= half and c == 0:
        return SUPPORTS
    if c >= half and s == 0:
        return CONTRADICTS
    return UNCLEAR


SCALE_CAVEATS = {
    "smoke": "The smoke scale trains a few episodes to test the pipeline; its verdicts say nothing about "
             "learning, nor whether the paper is right.",
    "quick": "The quick scale trains GridDoorKey15 (Fig. 4a) for the paper's first 12 epochs and every other "
             "run at a tiny budget. Fig. 4a's verdicts say what 12 epochs show: AD is still rising there while "
             "ADAE has converged, so checks of final success compare a rising curve with a plateau (C9 reads "
             "the other way over the paper's 31 epochs). The other panels learn nothing at this budget.",
    "early": "The early scale trains the paper's epoch but only the first few (2-5); its verdicts say what "
             "early learning shows, not the paper's full curves.",
}
"""What a verdict at each small scale can and cannot say (the paper scale needs no caveat)."""


def to_markdown(claims: list[Claim], scale: str, n_seeds: int, cfg: dict) -> str:
    out = [f"# Claims of the paper, checked at the `{scale}` scale", "",
           f"Seeds per curve: {n_seeds}; a check computed from fewer says so in its note, and a claim "
           "with such checks is marked * in the summary. Metrics per seed: *final* = mean test success "
           f"over the last {cfg['final_epochs']} epochs; *AUC* = normalised area under the success curve "
           "(0-1). "
           f"95 % CIs: percentile bootstrap over seeds ({cfg['bootstrap_samples']} resamples).", "",
           "Verdict rules. A directional check supports the claim when its whole CI is above 0 and "
           f"the estimate is at least {cfg['min_effect']:g}, contradicts it when the whole CI is below 0 "
           f"and the estimate at most -{cfg['min_effect']:g}, and cannot tell otherwise. A 'changes "
           f"little' check supports when its whole CI is below {cfg['equivalence_margin']:g}, contradicts "
           f"when its whole CI is above it. Checks where no compared curve reaches {cfg['min_effect']:g} "
           "cannot tell (nothing learned). A claim is supported when at least half of its checks support "
           "and none contradicts, contradicted in the mirror case, and undecided otherwise.", "",
           *([SCALE_CAVEATS[scale], ""] if scale in SCALE_CAVEATS else []),
           "## Summary", "", "| claim | statement | verdict | checks (supports / contradicts / cannot tell) |",
           "|---|---|---|---|"]
    for c in claims:
        v = [ch.verdict for ch in c.checks]
        out.append(f"| {c.id} | {c.text} | **{c.verdict}**{_fewer(c, n_seeds)} | {v.count(SUPPORTS)} / "
                   f"{v.count(CONTRADICTS)} / {v.count(UNCLEAR)} |")
    for c in claims:
        out += ["", f"## {c.id}: {c.text}", "", f"Tested by: {c.test}. Verdict: **{c.verdict}**.", ""]
        if c.caveat:
            out += [f"Caveat: {c.caveat}", ""]
        out += [
                "| scope | statistic | estimate | 95% CI | verdict | note |", "|---|---|---|---|---|---|"]
        if not c.checks:
            out.append("| - | the figure declaration has no panels for this claim | - | - | cannot tell | |")
        for ch in c.checks:
            est = "-" if math.isnan(ch.estimate) else f"{ch.estimate:+.3f}"
            ci = "-" if math.isnan(ch.ci[0]) else f"[{ch.ci[0]:+.3f}, {ch.ci[1]:+.3f}]"
            note = "; ".join(x for x in (ch.note, _seed_note(ch.seeds, n_seeds)) if x)
            out.append(f"| {ch.scope} | {ch.statistic} | {est} | {ci} | {ch.verdict} | {note} |")
    return "\n".join(out) + "\n"


def _seed_note(seeds: tuple[int, int], n_seeds: int) -> str:
    """'3 seeds per curve' or '3-5 seeds per curve' when a check had fewer than the scale's seeds."""
    lo, hi = seeds
    if not 0 < lo < n_seeds:
        return ""
    count = f"{lo}" if lo == hi else f"{lo}-{hi}"
    return f"{count} seed{'' if count == '1' else 's'} per curve"


def _fewer(c: Claim, n_seeds: int) -> str:
    """'*' when some check of the claim had fewer seeds than the scale's (the checks that say so)."""
    return "*" if any(_seed_note(ch.seeds, n_seeds) for ch in c.checks) else ""


def to_latex(claims: list[Claim], n_seeds: int) -> str:
    """The claims summary as a complete LaTeX tabular for the results sheet (a verdict marked *
    rests partly on fewer seeds than the scale's)."""
    def tex(s):
        for a, b in [("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#")]:
            s = s.replace(a, b)
        return s

    rows = []
    for c in claims:
        v = [ch.verdict for ch in c.checks]
        rows.append(f"{c.id} & {tex(c.text)} & {c.verdict}{_fewer(c, n_seeds)} & {v.count(SUPPORTS)}/"
                    f"{v.count(CONTRADICTS)}/"
                    f"{v.count(UNCLEAR)} \\\\")
    head = ("\\begin{tabular}{l>{\\raggedright\\arraybackslash}p{0.58\\textwidth}ll}\n\\toprule\n"
            "claim & statement (our wording) & verdict & checks s/c/?\\\\\n\\midrule\n")
    return head + "\n".join(rows) + "\n\\bottomrule\n\\end{tabular}\n"


def markdown_to_html(md: str, title: str) -> str:
    """Enough Markdown for the claims report: headings, paragraphs, tables, bold, code."""
    import re

    def inline(s):
        s = html.escape(s)
        s = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", s)
        s = re.sub(r"\*(.+?)\*", r"<i>\1</i>", s)
        return re.sub(r"`(.+?)`", r"<code>\1</code>", s)

    body, table = [], []

    def flush():
        if table:
            rows = [r for r in table if not re.fullmatch(r"\|(-+\|)+", r.replace(" ", ""))]
            cells = [[x.strip() for x in r.strip("|").split("|")] for r in rows]
            body.append("<table><tr>" + "".join(f"<th>{inline(c)}</th>" for c in cells[0]) + "</tr>"
                        + "".join("<tr>" + "".join(f"<td>{inline(c)}</td>" for c in r) + "</tr>"
                                  for r in cells[1:]) + "</table>")
            table.clear()

    for line in md.splitlines():
        if line.startswith("|"):
            table.append(line)
            continue
        flush()
        if line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            body.append(f"<h{level}>{inline(line.lstrip('#').strip())}</h{level}>")
        elif line.strip():
            body.append(f"<p>{inline(line)}</p>")
    flush()
    style = ("body{font-family:sans-serif;max-width:70em;margin:auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{style}</style></head><body>{''.join(body)}</body></html>\n")


def _main(smk) -> None:
    log = open_log(smk)
    spec = figspec.load(smk.input.spec)
    per_seed = pd.read_csv(smk.input.per_seed)
    cfg = dict(smk.params.cfg)
    data = Data(per_seed, int(cfg["bootstrap_samples"]), int(cfg["bootstrap_seed"]))
    claims = build_claims(spec)
    evaluate(claims, data, float(cfg["min_effect"]), float(cfg["equivalence_margin"]))
    md = to_markdown(claims, smk.wildcards.scale, int(smk.params.n_seeds), cfg)
    Path(smk.output.md).write_text(md)
    Path(smk.output.tex).write_text(to_latex(claims, int(smk.params.n_seeds)))
    Path(smk.output.html).write_text(markdown_to_html(md, f"A2 claims ({smk.wildcards.scale})"))
    for c in claims:
        print(f"{c.id}: {c.verdict}", file=log)


if "snakemake" in globals():
    _main(snakemake)  # noqa: F821
