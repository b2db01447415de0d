"""The report side of the study kit: writing a study's report bundle.

:func:`write_study_report` draws a study's figures, writes its document as report.md and
report.html (citations of the study specification linked, :func:`link_citations`) and its
``results.json`` with the stage times; :data:`VERDICTS` words a finding's ``holds``;
:func:`opening`, :func:`budget_text`, :func:`de_text`, :func:`tuning_text`, :func:`wall_text` and
:func:`placer` are the opening, the sentences and the figure placement every study's report
shares.
"""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Callable, Sequence

from agclab._io import atomic_write_text, make_out_dir
from agclab.report import Document, Table
from agclab.report.bundle import write_bundle
from agclab.studies.kit import utc

__all__ = ["VERDICTS", "opening", "budget_text", "de_text", "tuning_text", "wall_text", "SPEC_FILE", "cite_spec",
           "link_citations", "spec_text", "placer", "findings_section", "write_study_report"]


#: A finding's verdict in words, by its ``holds`` (None: the test could not decide).
VERDICTS = {True: "holds", False: "does not hold", None: "undecided"}


def de_text(settings: dict) -> str:
    """The DE's settings of a study as a phrase: ``rand/1/bin, F = 0.5, CR = 0.9``."""
    de = settings["de"]
    return f"{de['strategy']}, F = {de['F']}, CR = {de['CR']}"


def budget_text(settings: dict) -> str:
    """A study's tuning budget beside the paper's, as a phrase: ``NP = 50, 100 generations and
    30 independent runs per configuration (the paper: 50, 100 and 30)``."""
    return (f"NP = {settings['pop_size']}, {settings['generations']} generations and {settings['runs']} "
            "independent runs per configuration (the paper: 50, 100 and 30)")


def opening(doc: Document, results: dict, method: str) -> None:
    """A study report's first paragraph: its mode, ``method`` (one or more sentences: what
    was tuned and how), the wall time (:func:`wall_text`) and agclab's version."""
    doc.p(f"Mode **{results['mode']}**. {method} " + wall_text(results["run_info"])
          + f" agclab {results['agclab_version']}.")


def tuning_text(settings: dict) -> str:
    """How a study's configurations were tuned, as a phrase: ``the paper's DE (rand1bin, F =
    0.5, CR = 0.9) with NP = 50, ... (the paper: 50, 100 and 30), study seed 0``."""
    return f"the paper's DE ({de_text(settings)}) with {budget_text(settings)}, study seed {settings['seed']}"


def wall_text(info: dict) -> str:
    """The study's wall time, the runs reused, the runs' summed time (each run's own: a run
    in a lockstep group counts its share of the group's simulations) and the compile time
    counted apart, as a sentence (``info`` the ``run_info`` of ``results.json``)."""
    compile_s = info.get("compile_s_sum")
    return (f"Wall time {info['wall_s']:.0f} s"
            + (f" ({info['resumed_runs']} runs reused from an earlier invocation)" if info.get("resumed_runs") else "")
            + f"; the tuning runs took {info.get('runs_wall_s_sum', 0):.0f} s summed over runs (each run's own "
              "time)"
            + (f", and compiling or loading the simulator kernels {compile_s:.0f} s more (not counted as "
               "tuning time)" if compile_s is not None else "") + ".")


#: The study specification the reports cite ("spec section 7"), shipped with agclab
#: (``agclab/data/seed-study.md``, the same text as ``docs/seed-study.md``) and written
#: beside each report, whose citations link to its sections.
SPEC_FILE = "seed-study.md"


CITATION = re.compile(r"\bspec sections? (\d+)((?:\s*(?:-|–|,|and)\s*\d+)*)")


def cite_spec(text: str) -> str:
    """``text`` with each citation of the study spec (``spec section 7``, ``spec sections
    1-4``) a link to its first section in :data:`SPEC_FILE` (``seed-study.md#section-7``)."""
    return CITATION.sub(lambda m: f"[{m.group(0)}]({SPEC_FILE}#section-{m.group(1)})", text)


def link_citations(doc: Document) -> Document:
    """Every paragraph, list item, table note and figure caption of ``doc`` with its spec
    citations linked (table cells stay plain text: the CSV files hold them as they are)."""
    for i, b in enumerate(doc.blocks):
        if b[0] == "p":
            doc.blocks[i] = ("p", cite_spec(b[1]))
        elif b[0] == "ul":
            doc.blocks[i] = ("ul", [cite_spec(t) for t in b[1]])
        elif b[0] == "table" and b[1].note:
            b[1].note = cite_spec(b[1].note)
        elif b[0] == "figure" and b[1].caption:
            b[1].caption = cite_spec(b[1].caption)
    return doc


def spec_text() -> str:
    """The study specification as shipped with agclab."""
    from importlib.resources import files

    return files("agclab").joinpath("data", SPEC_FILE).read_text(encoding="utf-8")


def placer(doc: Document, figs: dict):
    """``fig(id)``: put figure ``id`` into ``doc`` where it was drawn (a missing one is skipped)."""
    def fig(fid):
        if fid in figs:
            doc.figure(figs[fid])

    return fig


def findings_section(doc: Document, findings: Sequence[dict], *, columns: Sequence[str],
                     row: Callable[[dict], list], title: Callable[[int, list], str], note: str,
                     verdict: Callable[[dict], str] = lambda f: VERDICTS[f["holds"]],
                     in_table: Callable[[dict], bool] = lambda f: True, overview: Sequence[str] = ()) -> None:
    """The "Findings" section a study's report opens with.

    A table ``claims``: one row per finding ``in_table`` (the claim, ``verdict(f)``, then
    ``row(f)``; ``columns`` names the columns after "claim"), titled ``title(held, shown)``
    with ``held`` the shown findings that hold; then the ``overview`` list, if any, and one
    paragraph per finding (every one, shown in the table or not) with its numbers.
    """
    doc.h(1, "Findings")
    shown = [f for f in findings if in_table(f)]
    held = sum(1 for f in shown if f["holds"] is True)
    doc.table(Table("claims", title(held, shown), ["claim", *columns],
                    [[f["claim"], verdict(f), *row(f)] for f in shown], note))
    if overview:
        doc.ul(overview)
    for f in findings:
        doc.p(f"**{f['claim']}** — {verdict(f)}. {f['text']}")


def write_study_report(data, out, figures, document, title: str) -> dict:
    """Write a study's report into ``out`` (default the study's ``--out``); returns results.

    ``figures(data, root, formats)`` draws the figures (a dict id -> :class:`FigureRef`);
    ``document(doc, R, S, figs)`` writes the report's body into ``doc``, a
    :class:`Document` titled ``title``, from the study's ``results`` ``R`` and their
    ``settings`` ``S`` (its first paragraph usually :func:`opening`); the stage times, the wall time
    and the finishing time go into ``results.json`` (PNG always among the formats: the
    HTML shows it).
    """
    o = data.options
    root = make_out_dir(Path(out if out is not None else o.out))
    t0 = time.perf_counter()
    prog = getattr(data, "_progress", None)
    formats = tuple(o.formats) if o is not None else ("png", "svg")
    if "png" not in formats:
        formats = ("png",) + formats
    if prog is not None:
        prog.stage_name("figures")
    figs = figures(data, root, formats)
    t_fig = time.perf_counter() - t0
    R = data.results
    R["run_info"]["stage_wall_s"]["figures"] = t_fig
    t_start = getattr(data, "_t_start", None)
    if t_start is not None:
        R["run_info"]["wall_s"] = time.perf_counter() - t_start
    doc = Document(title)
    document(doc, R, R["settings"], figs)
    doc = link_citations(doc)
    atomic_write_text(root / SPEC_FILE, spec_text())  # what the citations link to

    def stamp(R):  # the report's own time and the finishing time, into results.json
        R["report"]["files"]["spec"] = SPEC_FILE
        R["run_info"]["stage_wall_s"]["report"] = time.perf_counter() - t0 - t_fig
        R["run_info"]["finished_at"] = utc()
        if t_start is not None:
            R["run_info"]["wall_s"] = time.perf_counter() - t_start

    write_bundle(doc, root, R, formats, before_results=stamp)
    if prog is not None:
        prog.close()
    return R
