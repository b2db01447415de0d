"""``agclab catalogue-study`` (issue 10, item 7): the comparison command, run as a user runs it.

One ``agclab catalogue-study --quick --horizon 10`` (3 runs x NP 20 x 20 generations per
configuration, 7 configurations, 10 s simulated instead of 50 to keep the suite short) runs
in a subprocess once for the module (``quick``); the tests then check what it wrote:

* the exit status, the summary line, every figure (PNG and SVG), table (CSV), report.md,
  report.html and the resumable study folder of every configuration;
* ``results.json`` against its schema (``agclab.catalogue.schema``, docs/catalogue-study.md),
  and its statistics against the runs it lists, recomputed here with NumPy and SciPy
  (median, quartiles, Mann-Whitney U, A12, Holm's correction) to 1e-12 relative (the same
  formulas on the same doubles; the margin covers summation order);
* every claim: its verdict is the Holm-corrected test's (A significantly lower), its text
  gives the numbers and says "beats" or "does not beat" accordingly, also when the numbers
  are forced one way and the other, and the report's claims table and paragraphs say the same;
* ``--resume`` after an interruption (runs dropped, no results.json) gives the same
  results.json, wall times aside; a second invocation without ``--resume`` and a resume with
  other settings are refused with one line;
* bad options: exit status 2 and one line on stderr, nothing written;
* SIGTERM while tuning: exit status 143, the stop line, no results.json, no process left;
* the report in headless Chromium (the helper of ``tests/test_report_browser.py``): every
  image loads, every table renders, no console error, the claims table first and on the
  first screen with links to its figures, a first screen that is not blank.

The kernels are the ones ``tests/test_catalogue_controllers.py`` and the storage tests
compile (same structures), so on a warm cache the module takes about a minute.
"""

from __future__ import annotations

import base64
import copy
import csv
import io
import json
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agclab.catalogue.findings import findings, verdict_of
from agclab.catalogue.report import FIGURE_IDS, TABLE_IDS
from agclab.catalogue.schema import SchemaError, validate
from agclab.catalogue.study import COMPARISONS, CONFIGS, QUICK, CatalogueOptions
from agclab.cli import main
from agclab.components.registry import spec_of
from agclab.studies.findings import g as _g

ARGS = ["--quick", "--horizon", "10", "--workers", "1", "--no-progress"]


def agclab(*argv, timeout=1200):
    return subprocess.run([sys.executable, "-m", "agclab", "catalogue-study", *map(str, argv)],
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """``agclab catalogue-study --quick`` once for the module: (folder, results, stdout)."""
    out = tmp_path_factory.mktemp("catalogue") / "q"
    p = agclab(*ARGS, "--out", out)
    assert p.returncode == 0, p.stderr[-3000:]
    return out, json.loads((out / "results.json").read_text()), p.stdout


def strip_volatile(d):
    """results.json without wall times, timestamps and run bookkeeping."""
    if isinstance(d, dict):
        return {k: strip_volatile(v) for k, v in d.items() if k not in ("run_info", "wall_s")}
    if isinstance(d, list):
        return [strip_volatile(v) for v in d]
    return d


def read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


# --------------------------------------------------------------------------- the files


def test_quick_run_writes_every_file(quick):
    out, R, stdout = quick
    # a line per tuned configuration (its output is not a terminal), then the summary line
    lines = stdout.splitlines()
    assert [ln.split(" ")[3] for ln in lines[:7]] == [f"{k}/7" for k in range(1, 8)]
    assert all(ln.startswith("agclab catalogue-study: tuned ") for ln in lines[:7])
    assert lines[7].startswith("agclab catalogue-study: quick study in ")
    held = sum(f["holds"] is True for f in R["findings"])
    fo = {f["id"]: f for f in R["findings"]}["fopid_vs_fpid"]
    word = {True: "beats", False: "does not beat", None: "may or may not beat"}[fo["holds"]]
    assert f"{held}/7 claims hold; FOPID {word} FPID" in stdout
    for fid in FIGURE_IDS:
        for ext in ("png", "svg"):
            assert (out / "figures" / f"{fid}.{ext}").stat().st_size > 5000, (fid, ext)
    assert set(R["report"]["figures"]) == set(FIGURE_IDS)
    assert set(R["report"]["tables"]) == set(TABLE_IDS)
    md = (out / "report.md").read_text()
    for tid in TABLE_IDS:
        assert (out / "tables" / f"{tid}.csv").exists() and f"tables/{tid}.csv" in md, tid
    html = (out / "report.html").read_text()
    assert html.startswith("<!DOCTYPE html>") and html.count("data:image/png;base64,") == len(FIGURE_IDS)
    for c in CONFIGS:
        lines = (out / "runs" / c.key / "runs.jsonl").read_text().splitlines()
        assert len(lines) == QUICK["runs"], c.key
        assert (out / "runs" / c.key / "study.json").exists()
    assert not list(out.rglob("*.tmp"))                       # every write finished (atomic)


def test_quick_budget_and_options():
    o = CatalogueOptions(quick=True).resolved()
    assert (o.runs, o.pop, o.generations, o.mode) == (3, 20, 20, "quick")
    o = CatalogueOptions().resolved()
    assert (o.runs, o.pop, o.generations, o.mode) == (30, 50, 100, "full")   # the paper's budget
    assert CatalogueOptions(runs=5).resolved().mode == "custom"


# --------------------------------------------------------------------------- results.json


def test_results_json_matches_schema_and_its_runs(quick):
    from scipy.stats import mannwhitneyu

    from agclab.tuning.benchmark import holm

    out, R, _ = quick
    validate(R)
    assert R["schema"] == "agclab-catalogue-study/1" and R["mode"] == "quick"
    S = R["settings"]
    assert (S["runs"], S["pop_size"], S["generations"], S["horizon_s"]) == (3, 20, 20, 10.0)
    assert list(R["configurations"]) == [c.key for c in CONFIGS]
    vals = {}
    for c in CONFIGS:
        x = R["configurations"][c.key]
        assert x["controller"] == spec_of(c.controller) and x["study"] == c.study
        assert bool(x["storage"]) is c.storage and bool(x["sources"]) is c.sources
        assert x["storage"] == (["rfb1", "rfb2", "rfb3"] if c.storage else [])
        assert x["sources"] == (["wind1", "pv1"] if c.sources else [])
        assert set(x["best"]["params"]) == set(x["names"]) and len(x["runs"]) == 3
        v = np.array([np.inf if r["objective"] is None else r["objective"] for r in x["runs"]])
        vals[c.key] = v
        s = x["summary"]
        assert s["best"] == x["best"]["objective"] == v.min()
        np.testing.assert_allclose([s["median"], s["q25"], s["q75"]], np.percentile(v, [50, 25, 75]), rtol=1e-12)
        np.testing.assert_allclose(s["iqr"], s["q75"] - s["q25"], rtol=1e-12)
        r = x["response"]
        assert r["stable"] and r["objectives"]["itae"] == pytest.approx(s["best"], rel=1e-9)   # the best, again
        assert set(r["storage"]) == set(x["storage"]) and set(r["sources"]) == set(x["sources"])
        for d in r["storage"].values():
            assert d["peak_abs_p_pu"] <= d["pmax_pu"] + 1e-12                             # the converter's limit
    # the PID's best as a FOPID with lam = mu = 1: the same controller (the claim fopid_vs_pid's text makes)
    chk = R["checks"]["pid_as_fopid"]
    assert chk["itae"] == pytest.approx(R["configurations"]["pid"]["best"]["objective"], rel=1e-9)
    assert {k: v for k, v in chk["params"].items() if not k.endswith((".lam", ".mu"))} == \
        R["configurations"]["pid"]["best"]["params"]
    ps = []
    for c in COMPARISONS:
        t = R["comparisons"][c.id]
        a, b = vals[c.a], vals[c.b]
        m = mannwhitneyu(a, b, alternative="two-sided")
        a12 = (np.sum(a[:, None] < b[None, :]) + 0.5 * np.sum(a[:, None] == b[None, :])) / (a.size * b.size)
        np.testing.assert_allclose([t["p_value"], t["a12"]], [m.pvalue, a12], rtol=1e-12)
        ps.append(m.pvalue)
    p_holm = [R["comparisons"][c.id]["p_holm"] for c in COMPARISONS]
    np.testing.assert_allclose(p_holm, holm(ps), rtol=1e-12)
    # Holm by hand: sorted, times (m - i), running maximum, capped at 1
    order = np.argsort(ps)
    byhand = np.minimum(1, np.maximum.accumulate([(7 - i) * ps[j] for i, j in enumerate(order)]))
    np.testing.assert_allclose(np.array(p_holm)[order], byhand, rtol=1e-12)
    bad = copy.deepcopy(R)
    del bad["configurations"]["fopid"]["summary"]["iqr"]
    bad["comparisons"]["rfb_res"]["better"] = "A"
    with pytest.raises(SchemaError) as ei:
        validate(bad)
    assert len(ei.value.errors) == 2


def test_rfb_plant_is_the_seed_plant_plus_rfbs():
    """``fpid-rfb`` and ``fpid-res`` run on seed-paper-res without its sources / storage; without
    both it is the seed plant to rounding, so the RFB comparison under the step is like for like."""
    import agclab as ag

    load = ag.paper_load(ag.LoadKind.STEP)
    a = ag.compile_system(ag.load_builtin("seed-paper"), ag.FPID, facts=True)
    b = ag.compile_system(ag.load_builtin("seed-paper-res"), ag.FPID, facts=True, storage=False,
                          sources=False)
    assert a.layout.names == b.layout.names
    X = np.random.default_rng(3).uniform(a.layout.lower, a.layout.upper, (6, a.layout.size))
    ra = ag.simulate_population(a, X, load, horizon=5.0)
    rb = ag.simulate_population(b, X, load, horizon=5.0)
    np.testing.assert_array_equal(ra.stable, rb.stable)
    np.testing.assert_allclose(rb.objectives, ra.objectives, rtol=1e-12)


# --------------------------------------------------------------------------- the claims


def test_every_claim_follows_its_numbers(quick):
    out, R, _ = quick
    assert [f["id"] for f in R["findings"]] == [c.id for c in COMPARISONS]
    for f in R["findings"]:
        c = R["comparisons"][f["id"]]
        # a claim holds or not by its test; at too few runs for the test (the quick study's
        # 3 per configuration) it is undecided (None), whatever the medians say
        assert f["holds"] == verdict_of(c) == (None if c.get("note") else c["better"] == "a")
        for v in (c["median_a"], c["median_b"]):
            assert f"median {_g(v)}" in f["text"], (f["id"], v)
        assert f"Holm-corrected p = {_g(c['p_holm'], 3)}" in f["text"]
        assert (f"{c['a']} beats {c['b']}" in f["text"]) is (f["holds"] is True)
        assert (f"{c['a']} does not beat {c['b']}" in f["text"]) is (f["holds"] is False)
        assert f["figure"] in R["report"]["figures"]
        # the convergence sentence: the median best-so-far at the end against 20 % of the generations before
        for side in ("a", "b"):
            med = R["configurations"][c[f"{side}_key"]]["convergence"]["median"]
            np.testing.assert_allclose(f["numbers"][f"late_drop_{side}"], 1 - med[20] / med[16], rtol=1e-12)
        assert f"Over the last 4 generations the median best-so-far fell by {100 * f['numbers']['late_drop_a']:.2g} %" \
            in f["text"]
    fo = {f["id"]: f for f in R["findings"]}["fopid_vs_fpid"]
    said = [s for s in R["overview"] if s.startswith("FOPID ")]
    said = [s for s in R["overview"] if s.startswith(("FOPID ", "Whether FOPID beats FPID"))]
    start = {True: "FOPID beats FPID", False: "FOPID does not beat FPID", None: "Whether FOPID beats FPID is undecided"}
    assert len(said) == 1 and said[0].startswith(start[fo["holds"]])
    # the report says the same: the claims table, the paragraphs, the overview
    cols, rows = read_csv(out / "tables" / "claims.csv")
    verdict = {True: "holds", False: "does not hold", None: "undecided"}
    assert [r[:2] for r in rows] == [[f["claim"], verdict[f["holds"]]] for f in R["findings"]]
    md = (out / "report.md").read_text()
    for f in R["findings"]:
        assert f"**{f['claim']}** — {verdict[f['holds']]}. {f['text']}" in md
    for s in R["overview"]:
        assert f"- {s}" in md


@pytest.mark.parametrize("force", ["a", "b", None])
def test_claims_follow_forced_numbers(quick, force):
    """Force the FOPID/FPID test one way, the other and undecided: verdict and text follow."""
    out, R, _ = quick
    d = {k: v for k, v in copy.deepcopy(R).items() if k not in ("findings", "overview")}
    c = d["comparisons"]["fopid_vs_fpid"]
    c.update({"better": force, "significant": force is not None, "p_holm": 1e-6 if force else 0.5, "note": None,
              "a12": {"a": 0.9, "b": 0.1, None: 0.5}[force], "median_a": 0.25, "median_b": 0.375})
    d["configurations"]["fopid"]["summary"]["median"] = 0.25
    d["configurations"]["fpid"]["summary"]["median"] = 0.375
    f = {x["id"]: x for x in findings(d)}["fopid_vs_fpid"]
    assert f["holds"] is (force == "a")
    assert "median 0.25" in f["text"] and "median 0.375" in f["text"]
    assert f"Holm-corrected p = {'1e-06' if force else '0.5'}" in f["text"]
    if force == "a":
        assert "FOPID + IPFC beats FPID + IPFC" in f["text"]
    elif force == "b":
        assert "FOPID + IPFC does not beat FPID + IPFC: FPID + IPFC is significantly better" in f["text"]
    else:
        assert "FOPID + IPFC does not beat FPID + IPFC: no significant difference" in f["text"]
    from agclab.catalogue.findings import overview

    d["findings"] = findings(d)
    ov = [s for s in overview(d) if s.startswith("FOPID ")][0]
    assert ov.startswith({"a": "FOPID beats FPID on this plant (",
                          "b": "FOPID does not beat FPID on this plant: FPID is significantly better",
                          None: "FOPID does not beat FPID on this plant: the difference is not significant"}[force])
    # no stable run on either side: undecided
    c.update({"median_a": None, "median_b": None, "better": None})
    assert {x["id"]: x for x in findings(d)}["fopid_vs_fpid"]["holds"] is None


# --------------------------------------------------------------------------- resume


def test_resume_gives_the_same_results(quick, tmp_path, capsys):
    out, R, _ = quick
    b = tmp_path / "b"
    shutil.copytree(out, b)
    # an interrupted study: the last runs of two configurations and the report are missing
    for key in ("fopid", "fpid-rfb-res"):
        p = b / "runs" / key / "runs.jsonl"
        p.write_text(p.read_text().splitlines()[0] + "\n")
    (b / "results.json").unlink()
    # the two refusals in this process (the command's own checks, before any work); the
    # resume itself as a user runs it
    code, _, err = _run(capsys, *ARGS, "--out", b)         # without --resume: refused, nothing lost
    assert code == 2 and len(err.strip().splitlines()) == 1 and "--resume" in err, err
    assert "Traceback" not in err
    p = agclab(*ARGS, "--resume", "--no-svg", "--out", b)
    assert p.returncode == 0, p.stderr[-3000:]
    c = json.loads((b / "results.json").read_text())
    assert c["run_info"]["resumed_runs"] == 7 * 3 - 4
    sa, sc = strip_volatile(R), strip_volatile(c)
    for s in (sa, sc):
        s["report"]["figures"] = None                      # SVG skipped in the resumed one
    assert sc == sa
    code, _, err = _run(capsys, *ARGS, "--resume", "--pop", "21", "--out", b)   # other settings: refused, not mixed
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "differ" in err or "different" in err, err


# --------------------------------------------------------------------------- bad options


def _run(capsys, *argv):
    try:
        code = main(["catalogue-study", *map(str, argv)])
    except SystemExit as e:       # argparse's usage errors
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv, needle", [
    (["--runs", "0"], "--runs: 0"),
    (["--pop", "3"], "--pop: 3"),
    (["--generations", "-1"], "--generations: -1"),
    (["--seed", "-2"], "--seed: -2"),
    (["--workers", "0"], "--workers: 0"),
    (["--alpha", "1.5"], "--alpha: 1.5"),
    (["--horizon", "0"], "--horizon/--dt"),
    (["--dt", "-0.01"], "--horizon/--dt"),
    (["--runs", "many"], "invalid int value"),
    (["--workers", "2", "--dask", "local"], "not allowed with argument"),
    (["--frobnicate"], "unrecognized arguments"),
])
def test_bad_options_exit_2_with_one_line(capsys, tmp_path, argv, needle):
    code, out, err = _run(capsys, *argv, "--no-progress", "--out", tmp_path / "o")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    # agclab's own checks and the subcommand's parser name the subcommand; an unknown option is
    # the top-level parser's
    assert lines[0].startswith(("agclab catalogue-study: error:", "agclab: error:")) and needle in lines[0], lines[0]
    assert not (tmp_path / "o").exists()


def test_out_that_is_a_file(capsys, tmp_path):
    f = tmp_path / "f"
    f.write_text("keep me\n")
    code, out, err = _run(capsys, "--quick", "--no-progress", "--out", f)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "is an existing file" in err, err
    assert f.read_text() == "keep me\n"


# --------------------------------------------------------------------------- SIGTERM


def test_sigterm_stops_the_study(tmp_path):
    """SIGTERM while the first configuration is tuned: 143, the stop line, no report, and no
    process of the command's tree (the background compile included) left behind."""
    pytest.importorskip("psutil")
    if not sys.platform.startswith("linux"):
        pytest.skip("POSIX signals and /proc")
    from tests.test_stopping import agclab as popen
    from tests.test_stopping import stop, wait_for

    proc = popen("catalogue-study", "--runs", "2", "--pop", "8", "--generations", "2000", "--horizon", "5",
                 "--workers", "1", "--no-progress", "--out", str(tmp_path))
    wait_for(lambda: (tmp_path / "runs" / "pid" / "study.json").exists(), proc, "the first configuration")
    status, err, left = stop(proc, signal.SIGTERM)
    assert status == 143, err
    assert "agclab: terminated (SIGTERM)" in err and "Traceback" not in err, err
    assert not left, f"still running after SIGTERM: {left}"
    assert not (tmp_path / "results.json").exists()


# --------------------------------------------------------------------------- in a browser


@pytest.fixture(scope="module")
def page(quick, tmp_path_factory):
    """The quick report opened in headless Chromium: (browser, what the page says, screenshot)."""
    from tests.test_report_browser import _FACTS, Browser, _need_chromium

    _need_chromium()
    out, R, _ = quick
    b = Browser(tmp_path_factory.mktemp("chromium-profile"))
    try:
        b.open((out / "report.html").resolve().as_uri())
        b.evaluate("new Promise(r => { if (document.readyState === 'complete') r(); else "
                   "window.addEventListener('load', r); })")
        facts = b.evaluate(_FACTS)
        shot = base64.b64decode(b.call("Page.captureScreenshot", {"format": "png"})["data"])
        yield b, facts, shot
    finally:
        b.close()


def test_report_renders_in_a_browser(quick, page):
    from tests.test_report_browser import HEIGHT, WIDTH

    out, R, _ = quick
    b, facts, shot = page
    assert b.errors() == []
    imgs = facts["images"]
    assert len(imgs) == len(R["report"]["figures"]) == len(facts["figures"]) == len(FIGURE_IDS)
    assert not [i["alt"] for i in imgs if not (i["complete"] and i["w"] > 0 and i["h"] > 0)]
    tables = {t["cls"]: t for t in facts["tables"]}
    assert set(tables) == set(R["report"]["tables"])
    for tid, t in tables.items():
        csv_rows = (out / R["report"]["tables"][tid]["csv"]).read_text().splitlines()
        assert t["rows"] == len(csv_rows) >= 2, tid
        assert set(t["cells"]) == {t["head"]} and t["head"] == len(R["report"]["tables"][tid]["columns"]), tid
        assert t["w"] > 100 and t["h"] > 20, tid
    first = facts["tables"][0]                                  # the claims, on the first screen
    assert first["cls"] == "claims" and first["top"] < HEIGHT and first["rows"] == len(R["findings"]) + 1
    assert [h for h, _ in first["links"]] == [f"#{f['figure']}" for f in R["findings"]]
    assert all(ok for _, ok in first["links"])
    from matplotlib.image import imread

    img = imread(io.BytesIO(shot), format="png")[:, :, :3]
    assert img.shape[:2] == (HEIGHT, WIDTH)
    background = np.median(img.reshape(-1, 3), axis=0)
    ink = np.any(np.abs(img - background) > 0.1, axis=2).mean()
    colours = np.unique((img.reshape(-1, 3) * 255).astype(np.uint8), axis=0).shape[0]
    assert ink > 0.02 and colours > 8, (ink, colours)
