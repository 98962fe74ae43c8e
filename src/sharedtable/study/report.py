"""The analysis report, as markdown (figures linked) or standalone HTML (figures embedded).

Rendering only: the numbers come from :class:`~sharedtable.study.analysis.StudyResults`.
:func:`document` lays the report out once as plain-text blocks (headings, paragraphs of styled
spans, tables, lists); two Jinja2 templates turn the blocks into markdown and HTML. Every piece
of text passes through an escaping filter in both (user text such as an ``exclusion_reason``
with a newline and ``# heading`` stays text), HTML by Jinja2's autoescape.
"""

from __future__ import annotations

import base64
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from sharedtable.study.analysis import MeasureResult, StudyResults, p_text

DF_NOTE = (
    "The paper reports F(3,60) for its two-way repeated-measures ANOVAs. A 2 x 2 "
    "within-subjects ANOVA with N participants tests each effect on (1, N - 1) degrees of "
    "freedom, F(1,15) for N = 16; (3, 60) are the dfs of a one-way between-groups ANOVA of "
    "the 64 trials as 4 independent groups. The dfs below are the correct within-subject ones."
)

FIGURE_CAPTIONS = {
    "fig5_objective.png": "Objective measures (cf. paper Fig. 5).",
    "fig6_subjective.png": "Subjective measures, items recoded so higher is better "
    "(cf. paper Fig. 6).",
    "robot_time.png": "Robot task time (cf. paper Table IV).",
}


@dataclass
class Block:
    """One block of the report.

    Attributes:
        kind: ``heading``, ``paragraph``, ``banner``, ``table``, ``list`` or ``figures``.
        level: Heading level.
        spans: ``(style, text)`` pieces of a paragraph or heading; style is ``""``,
            ``"strong"`` or ``"code"``.
        rows: Table rows (the first is the header) or list items (one cell each).
    """

    kind: str
    level: int = 0
    spans: list[tuple[str, str]] = field(default_factory=list)
    rows: list[list[str]] = field(default_factory=list)


def _num(value: float | None, digits: int = 3) -> str:
    if value is None or not math.isfinite(value):
        return "n/a"
    if value != 0 and abs(value) < 10 ** (-digits):
        return f"{value:.1e}"
    return f"{value:.{digits}f}"


def _p(value: float | None) -> str:
    if value is None or not math.isfinite(value):
        return "n/a"
    return "< 0.001" if value < 0.001 else f"{value:.3f}"


def _df(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else f"{value:.2f}"


def _star(p: float | None, alpha: float) -> str:
    return " *" if p is not None and math.isfinite(p) and p < alpha else ""


def _text(*spans: tuple[str, str] | str) -> Block:
    return Block("paragraph", spans=[("", s) if isinstance(s, str) else s for s in spans])


def _heading(level: int, *spans: tuple[str, str] | str) -> Block:
    return Block("heading", level, [("", s) if isinstance(s, str) else s for s in spans])


def _headline(result: MeasureResult, alpha: float) -> str:
    """One-cell summary of the primary test of a measure."""
    if result.primary == "anova" and result.anova is not None:
        return "; ".join(
            f"{t.source}: F({_df(t.df1)},{_df(t.df2)}) = {_num(t.f, 2)}, {p_text(t.p)}"
            f"{_star(t.p, alpha)}"
            for t in result.anova.terms
        )
    return "; ".join(
        f"{w.factor} ({w.level}): W = {_num(w.statistic, 1)}, {p_text(w.p)}{_star(w.p, alpha)}"
        for w in result.wilcoxon
    )


def _measure_blocks(result: MeasureResult, alpha: float) -> list[Block]:
    m = result.measure
    test = "two-way RM ANOVA" if result.primary == "anova" else "Wilcoxon"
    blocks = [
        _heading(3, f"{m.label} (", ("code", m.key), ")"),
        _text(
            "Primary test: ",
            ("strong", test),
            f" ({result.decision}). {result.reason[0].upper()}{result.reason[1:]}. The paper "
            f"used: {'ANOVA' if m.paper_test == 'anova' else 'Wilcoxon signed-rank'}.",
        ),
    ]
    if result.reliability is not None:
        r = result.reliability
        reported = "" if r.reported_alpha is None else f"; paper: {r.reported_alpha:.3f}"
        blocks.append(
            _text(
                f"Cronbach's alpha = {_num(r.alpha)} (95% cluster-bootstrap CI "
                f"{_num(r.ci_low)}-{_num(r.ci_high)}, {r.n_boot} resamples of {r.n_clusters} "
                f"participants, {r.n_observations} questionnaires{reported})."
            )
        )
    rows = [["robot", "scenario", "n", "mean", "SD", "median", "IQR"]]
    rows += [
        [d.robot, d.scenario, str(d.n), _num(d.mean), _num(d.sd), _num(d.median),
         f"{_num(d.q1)}-{_num(d.q3)}"]
        for d in result.descriptives
    ]  # fmt: skip
    blocks.append(Block("table", rows=rows))
    if result.normality:
        rows = [["Shapiro-Wilk on", "W", "n", "p", "normal"]]
        rows += [
            [c.data, _num(c.w), str(c.n), _p(c.p),
             ("yes" if c.normal else "no") + (f" ({c.note})" if c.note else "")]
            for c in result.normality
        ]  # fmt: skip
        blocks.append(Block("table", rows=rows))
    if result.anova is not None:
        rows = [["effect", "F", "df1", "df2", "p", "partial eta^2", "generalized eta^2"]]
        rows += [
            [t.source, _num(t.f, 2), _df(t.df1), _df(t.df2), _p(t.p) + _star(t.p, alpha),
             _num(t.np2), _num(t.ng2)]
            for t in result.anova.terms
        ]  # fmt: skip
        blocks.append(Block("table", rows=rows))
    rows = [["Wilcoxon", "W", "n (non-zero)", "p", "p (Holm)", "rank-biserial r", "median diff"]]
    rows += [
        [w.comparison, _num(w.statistic, 1), f"{w.n}/{w.n_pairs}", _p(w.p) + _star(w.p, alpha),
         _p(w.p_holm), _num(w.rbc), _num(w.median_difference)]
        for w in result.wilcoxon
    ]  # fmt: skip
    blocks.append(Block("table", rows=rows))
    blocks += [_text(f"Note: {note}.") for note in sorted({w.note for w in result.wilcoxon} - {""})]
    return blocks


def document(results: StudyResults, figures: Mapping[str, str] | None = None) -> list[Block]:
    """The report as blocks of plain text (see :class:`Block`).

    Args:
        results: The analysis.
        figures: Optional ``{file name: link or data URI}`` of the figures.
    """
    blocks = [_heading(1, "User-study analysis")]
    if results.synthetic:
        blocks.append(
            Block(
                "banner",
                spans=[
                    ("strong", "SYNTHETIC DATA"),
                    ("", " - generated by "),
                    ("code", "sharedtable study example"),
                    ("", ", not collected in a study. Do not report these numbers as findings."),
                ],
            )
        )
    n = len(results.participants)
    robots = results.levels.get("robot", ())
    scenarios = results.levels.get("scenario", ())
    cells = len(robots) * len(scenarios)
    blocks.append(
        _text(
            f"Participants analysed: N = {n} ({cells * n} trials), design {len(robots)} (robot: "
            f"{', '.join(robots)}) x {len(scenarios)} (scenario: {', '.join(scenarios)}), both "
            "within subjects."
        )
    )
    if results.excluded:
        blocks.append(_text("Excluded participants (column ", ("code", "excluded"), "):"))
        items = [
            [" ".join(f"{pid}: {reason or 'no reason given'}".split())]
            for pid, reason in results.excluded.items()
        ]
        blocks.append(Block("list", rows=items))
    blocks += [
        _text(
            f"Significance level {results.alpha} (* marks p below it); normality checks at "
            f"{results.normality_alpha}; test choice: method ",
            ("code", results.method),
            ". Reverse-keyed items are recoded as 6 - x. Wilcoxon W = min(R+, R-) has no degrees "
            "of freedom: its n is the number of non-zero paired differences; rank-biserial r > 0 "
            "means the first level is larger. Robot effects are later level - reference level "
            f"({' - '.join(robots[::-1][:1] + robots[:1])} for the paper's), scenario effects "
            f"likewise ({' - '.join(scenarios[::-1][:1] + scenarios[:1])}).",
        ),
        _text(f"Degrees of freedom: {DF_NOTE}"),
        _heading(2, "Summary"),
    ]
    rows = [["measure", "primary test", "result"]]
    rows += [
        [r.measure.label, "RM ANOVA" if r.primary == "anova" else "Wilcoxon",
         _headline(r, results.alpha)]
        for r in results.measures.values()
    ]  # fmt: skip
    blocks.append(Block("table", rows=rows))
    if results.supportive_actions:
        blocks.append(_text("Supportive actions (mean per trial; descriptive only):"))
        keys = [f"{r}/{s}" for r in robots for s in scenarios]
        rows = [["agent", *keys, "total"]]
        rows += [
            [agent.split("_")[0], *(_num(v[c], 2) for c in keys), _num(v["total"], 0)]
            for agent, v in results.supportive_actions.items()
        ]
        blocks.append(Block("table", rows=rows))
    if figures:
        blocks.append(_heading(2, "Figures"))
        blocks.append(
            Block("figures", rows=[[FIGURE_CAPTIONS.get(k, k), v] for k, v in figures.items()])
        )
    blocks.append(_heading(2, "Measures"))
    for result in results.measures.values():
        blocks += _measure_blocks(result, results.alpha)
    return blocks


_MD_SPECIAL = re.compile(r"([\\`*_\[\]|#]|<(?=[A-Za-z/!?]))")


def md_escape(text: Any) -> str:
    """Markdown-safe inline text: one line; emphasis, code, links, tables, headings and HTML
    tags backslash-escaped (``<`` only where it would open a tag, so ``p < 0.001`` stays)."""
    line = re.sub(r"\s+", " ", str(text))
    return _MD_SPECIAL.sub(r"\\\1", line)


def _code(text: Any) -> str:
    """A markdown code span (backticks inside become quotes; spans cannot escape them)."""
    return "`" + re.sub(r"\s+", " ", str(text)).replace("`", "'") + "`"


def _environment(autoescape: bool) -> Any:
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("sharedtable.study", "templates"),
        autoescape=autoescape,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        undefined=jinja2.StrictUndefined,
    )
    env.filters["md"] = md_escape
    env.filters["code"] = _code
    return env


def render_markdown(results: StudyResults, figures: Mapping[str, str] | None = None) -> str:
    """The report as markdown.

    Args:
        results: The analysis.
        figures: Optional ``{file name: relative path}`` of figures to link.

    Returns:
        The markdown text.
    """
    template = _environment(autoescape=False).get_template("report.md.j2")
    text = template.render(blocks=document(results, figures))
    return re.sub(r"\n{3,}", "\n\n", text).rstrip() + "\n"


def render_html(results: StudyResults, figures: Mapping[str, bytes] | None = None) -> str:
    """The report as one standalone HTML page with the PNG figures embedded as base64.

    Args:
        results: The analysis.
        figures: Optional ``{file name: PNG bytes}``.

    Returns:
        The HTML document.
    """
    uris = {
        name: "data:image/png;base64," + base64.b64encode(png).decode("ascii")
        for name, png in (figures or {}).items()
    }
    template = _environment(autoescape=True).get_template("report.html.j2")
    return template.render(blocks=document(results, uris))
