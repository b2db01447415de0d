"""A property-based sweep of the command line: whatever a user types, agclab answers with
a result (exit 0) or one line of error (exit 2), never a traceback, and never leaves a
half-written file (issue 12, item 4).

``agclab simulate``, ``tune``, ``robustness``, ``linear`` and ``compare`` are run
in-process (``agclab.cli.main(argv)``; argparse's usage errors arrive as
``SystemExit(2)``) with generated arguments and files:

* numbers of every magnitude and sign, NaN and infinities, ``1e999``, subnormals,
  non-ASCII digits, empty strings and words, in every numeric option;
* TOML descriptions mutated from the built-in study: values of the wrong type, unicode
  names, missing tables, unknown keys; garbage bytes, an empty file, a sparse 1 TiB file,
  a folder;
* load CSVs with odd rows (too many or too few columns, words, NaN, times going back, a
  BOM, NUL bytes, quotes), parameter files that are JSON arrays, scalars, objects with
  wrong values, deeply nested, folders or empty;
* ``compare`` on study folders with damaged ``runs.jsonl`` / ``study.json``.

After every run the output folder is checked: no temporary file is left, every JSON
file parses, every CSV is rectangular, every PNG is complete.

Two limits keep each example cheap without changing what is tested: ``MAX_STEPS`` is
lowered to 600 steps and ``AGCLAB_MEMORY_LIMIT`` to 256 MiB for the sweep, so long or
large requests take the refusal path (exit 2) that ``tests/test_hardening.py`` checks at
the real limits.  Options that would make numba compile a new kernel (another ``dt``, a
derivative bandwidth N, other structures) are drawn from the values the rest of the
suite compiles anyway, plus invalid ones.  The examples are derandomized, so CI runs the
same ones every time.

That sweep checks the form of every answer, not its content: with every ``agclab linear``
refused it passed.  The second half of the file (issue 19, item 3) has an oracle:

* a VALID stratum per command (simulate, tune, linear; studies and benchmark-optimizers
  as fixed examples): options that must succeed, drawn by hypothesis over the plants,
  storage options (``--storage``, ``--storage-input``, ``--storage-pmax 0``,
  ``--no-sources``), controllers, optimisers (``de``, ``pso``, ``cma``,
  ``nevergrad:...``, ``pymoo:...``, ``--objectives itae,effort``) and loads; each must exit
  0 with strict JSON whose keys and values are those asked for (system, controller,
  horizon, the given ``--params`` echoed, the evaluations counted exactly, one record
  per run, the storage's parameters or states present or absent, ``linear``'s spectral
  abscissa and verdict recomputed from its eigenvalues).  Each test asserts it drew at
  least ``MIN_VALID`` (10) examples of its ``STRATA`` (30) and that all of them exited 0;
* an INVALID stratum: every bad option in the lists ``_SIM_BAD``, ``_CAT_BAD``,
  ``_TOML_BAD`` (``[[storage]]``, ``[[sources]]``, top-level keys), ``_TUNE_BAD``,
  ``_LINEAR_BAD`` and ``_STUDY_BAD`` is a parametrized case, tried on 3 valid commands
  that hypothesis draws; it must exit 2 with one line naming the option (its name
  without dashes, ``_`` read as ``-``; a TOML field by its path) before any kernel is
  built (``get_kernels`` raises), so FOPID, TID, PIDN and FPID3, catalogue-study and
  reproduce are swept there without a compile.  Their valid runs compile kernels cold
  for minutes and are left to their own test files.

Mutants tried (by hand, then reverted): ``cmd_linear`` refusing every command: the valid
linear stratum and every invalid linear case fail (the old sweep passed); the
``--storage-pmax`` message without the option's name ("power limit nan; ..."): the 8
cases that reach that check fail (simulate, the four catalogue controllers, tune,
linear), the two whose command has no storage device in the loop rightly pass;
``--band`` parsed after the simulation again (as before this change): ``--band=zz`` and
``--band=abs:`` fail, because the command reached the kernels.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import shutil
import struct
import tempfile
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings, strategies as st

import agclab.simulate as agsim
from agclab.cli import main
from tests.test_config_errors import to_toml

ROOT = Path(__file__).resolve().parents[1]
SEED_DOC = tomllib.loads((ROOT / "src/agclab/data/seed-paper.toml").read_text())
#: Examples per command (SWEEP_EXAMPLES=N SWEEP_RANDOM=1 hunts with more and new ones).
SWEEP = settings(max_examples=int(os.environ.get("SWEEP_EXAMPLES", "50")), deadline=None,
                 derandomize=not os.environ.get("SWEEP_RANDOM"), database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                        HealthCheck.data_too_large])


@pytest.fixture(autouse=True)
def _cheap(monkeypatch):
    monkeypatch.setattr(agsim, "MAX_STEPS", 600)
    monkeypatch.setenv("AGCLAB_MEMORY_LIMIT", "256M")


# --------------------------------------------------------------------------- values

_WEIRD = ["nan", "NaN", "inf", "-inf", "1e999", "-1e999", "0", "-0", "-0.0", "1e-320", "5e-324",
          "1e308", "-1", "1e9", "1e20", "2**3", "0x10", "", " ", "1,2", "½", "١٢", "1_000", "٣.٥",
          "ten", "None", "true", "∞", "1e", "9" * 40]


def numbers():
    """Any number as text: every magnitude and sign, non-finite values, and non-numbers."""
    return st.one_of(
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.integers(-2**70, 2**70).map(str),
        st.integers(-3, 12).map(str),
        st.sampled_from(_WEIRD))


def small_or(*good: str):
    """Mostly (3 in 4) the given sensible values, else any number."""
    return st.one_of(st.sampled_from(good), st.sampled_from(good), st.sampled_from(good), numbers())


def vectors(sizes=(3, 6, 9, 12, 15, 18, 21)):
    """A --params list: mostly of a layout's length and in the bounds, else anything."""
    good = st.integers(0, len(sizes) - 1).flatmap(
        lambda i: st.lists(small_or("0.5", "1", "0", "1.9"), min_size=sizes[i], max_size=sizes[i]))
    return st.one_of(good, good, st.lists(numbers(), max_size=22)).map(",".join)


_TEXT = st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=12)
CONTROLLERS = ["i", "pi", "pid", "fpid", "none", "examples/my_pi.py:MyPI", "examples/nope.py:X",
               "examples/my_pi.py:Nope", "os:path", "agclab:__version__", "ünïcode", "fpid ", ""]
DT = ["0.01", "0", "-0.01", "nan", "inf", "1e-9", "0.003", "x", "1e999"]  # 0.01 or invalid
HORIZON = ["0.1", "0.2", "0.5", "1", "3"]


def opt(name: str, values):
    return st.tuples(st.just(name), values)


def flag(name: str):
    return st.just((name,))


@st.composite
def argv_of(draw, command: str, options: list, required=()):
    """``[command, *required, *chosen options]``; each option a (name, value) or (flag,)."""
    chosen = draw(st.lists(st.sampled_from(range(len(options))), unique=True, max_size=4))
    argv = [command, *required]
    for i in chosen:
        item = draw(options[i])
        argv += [str(x) for x in item]
    if draw(st.integers(0, 30)) == 0:            # now and then a stray token
        argv.insert(draw(st.integers(1, len(argv))), draw(_TEXT))
    return argv


# --------------------------------------------------------------------------- files

def _seed_doc():
    return json.loads(json.dumps(SEED_DOC))


_TOML_VALUES = st.one_of(numbers().map(lambda s: s), st.floats(allow_nan=True, allow_infinity=True),
                         st.integers(-2**63, 2**63 - 1), st.booleans(), _TEXT,
                         st.lists(st.integers(-3, 3), max_size=3), st.just({"a": 1}))
_NUMERIC = ("Kp", "Tp", "B", "Pr", "Tg", "Tt", "Kr", "Tr", "R")


@st.composite
def toml_files(draw, folder: Path) -> str:
    """A system description: the built-in study mutated, or something that is no TOML."""
    kind = draw(st.sampled_from(["mutated", "mutated", "mutated", "garbage", "empty", "huge", "folder",
                                 "missing", "bom"]))
    p = folder / f"sys{draw(st.integers(0, 3))}.toml"
    if kind == "folder":
        p.mkdir(exist_ok=True)
        return str(p)
    if kind == "missing":
        return str(folder / "absent.toml")
    if kind == "huge":
        with open(p, "wb") as fh:
            fh.truncate(1 << 40)
        return str(p)
    if kind in ("garbage", "empty"):
        p.write_bytes(b"" if kind == "empty" else draw(st.binary(max_size=64)))
        return str(p)
    doc = _seed_doc()
    for _ in range(draw(st.integers(1, 3))):
        what = draw(st.sampled_from(["number", "wrong-type", "rename", "drop-table", "drop-key",
                                     "unknown-key", "controller"]))
        if what == "number":   # same structure: a plant coefficient of any value
            a = draw(st.sampled_from(doc.get("areas") or [{}]))
            if isinstance(a, dict):
                a[draw(st.sampled_from(_NUMERIC))] = draw(st.one_of(
                    st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**63, 2**63 - 1)))
        elif what == "wrong-type":
            tab = draw(st.sampled_from(["areas", "lines", "facts"]))
            rows = doc.get(tab)
            if isinstance(rows, list) and rows and isinstance(rows[0], dict):
                row = draw(st.sampled_from(rows))
                if row:
                    key = draw(st.sampled_from(sorted(row)))
                    val = draw(_TOML_VALUES)
                    if key in ("unit", "kind") and val in ("hydro", "gas", "nonreheat", "tcsc", "sssc", "tcps",
                                                           "upfc"):
                        val = "steam"   # another valid kind would be a new structure to compile
                    row[key] = val
        elif what == "rename":   # unicode names: the same structure
            names = {a["name"]: draw(st.sampled_from(["Ärea", "北区", "zone 𝔸", "a\tb", "x.y", "", "ārea"]))
                     + str(i) for i, a in enumerate(doc.get("areas", [])) if isinstance(a, dict) and "name" in a}
            for a in doc.get("areas", []):
                if isinstance(a, dict) and a.get("name") in names:
                    a["name"] = names[a["name"]]
            for ln in doc.get("lines", []):
                if isinstance(ln, dict):
                    ln["from"], ln["to"] = names.get(ln.get("from"), ln.get("from")), names.get(ln.get("to"),
                                                                                             ln.get("to"))
            for f in doc.get("facts", []):
                if isinstance(f, dict):
                    f["line"] = [names.get(x, x) for x in f.get("line", [])]
                    f["src"] = names.get(f.get("src"), f.get("src"))
            doc["name"] = draw(_TEXT)
        elif what == "drop-table":
            tab = draw(st.sampled_from(["areas", "lines", "facts", "name"]))
            doc.pop(tab, None)
            if tab == "lines" and "facts" not in doc:
                doc["facts"] = SEED_DOC["facts"]   # an error, not a system without lines to compile
        elif what == "drop-key":
            a = draw(st.sampled_from(doc.get("areas") or [{}]))
            if isinstance(a, dict) and a:
                a.pop(draw(st.sampled_from(sorted(a))))
        elif what == "unknown-key":
            doc[draw(st.sampled_from(["bogus", "Areas", "ünknown"]))] = draw(_TOML_VALUES)
        else:   # the same controller in every area (a structure the suite compiles)
            kind = draw(st.sampled_from(["pi", "fpid", "zz", "examples/my_pi.py:MyPI"]))
            val = draw(st.one_of(st.just(kind), _TOML_VALUES))
            for a in doc.get("areas", []):
                if isinstance(a, dict):
                    a["controller"] = {"kind": val}
    text = to_toml(doc)
    try:
        tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        pass   # a TOML error is an answer too
    p.write_text(text, encoding="utf-8")
    return str(p)


_CSV_ROWS = st.lists(st.lists(st.one_of(numbers(), st.sampled_from(["0", "0.1", "1", "2"])), min_size=0,
                              max_size=6), max_size=6)


@st.composite
def csv_files(draw, folder: Path) -> str:
    kind = draw(st.sampled_from(["rows", "rows", "rows", "good", "binary", "empty", "huge", "folder", "nul"]))
    p = folder / f"load{draw(st.integers(0, 3))}.csv"
    if kind == "folder":
        p.mkdir(exist_ok=True)
        return str(p)
    if kind == "huge":
        with open(p, "wb") as fh:
            fh.truncate(1 << 40)
        return str(p)
    if kind == "binary":
        p.write_bytes(draw(st.binary(max_size=80)))
    elif kind == "empty":
        p.write_bytes(b"")
    elif kind == "nul":
        p.write_bytes(b"t,a,b,c\n0,\x00,1,2\n")
    elif kind == "good":
        p.write_text("t,a1,a2,a3\n0,0.1,0.01,0.2\n0.05,0.0,0.02,0.1\n1,0,0,0\n")
    else:
        header = draw(st.sampled_from(["t,a1,a2,a3", "t,a1", "", "\ufefft,a,b,c", '"t","a","b","c"', "t;a;b;c"]))
        rows = draw(_CSV_ROWS)
        p.write_text(header + "\n" + "\n".join(",".join(r) for r in rows) + "\n", encoding="utf-8")
    return str(p)


_JSON_VALUE = st.recursive(
    st.one_of(st.floats(allow_nan=False, allow_infinity=False), st.integers(-2**70, 2**70), st.booleans(),
              st.none(), _TEXT),
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(_TEXT, inner, max_size=3)),
    max_leaves=5)
PARAM_NAMES = ["area1.KI", "area1.KP", "area2.K1", "ipfc1.T", "ipfc3.kb", "area9.KI", "", "ü"]


@st.composite
def params_files(draw, folder: Path) -> str:
    kind = draw(st.sampled_from(["object", "object", "array", "scalar", "nested", "deep", "folder", "empty",
                                 "huge", "binary", "best"]))
    p = folder / f"params{draw(st.integers(0, 3))}.json"
    if kind == "folder":
        p.mkdir(exist_ok=True)
        return str(p)
    if kind == "huge":
        with open(p, "wb") as fh:
            fh.truncate(1 << 40)
        return str(p)
    if kind == "object":
        d = {draw(st.sampled_from(PARAM_NAMES)): draw(st.one_of(st.floats(), st.integers(-2**70, 2**70),
                                                                 _JSON_VALUE))
             for _ in range(draw(st.integers(0, 4)))}
        text = json.dumps(d, allow_nan=True)
    elif kind == "array":
        text = json.dumps(draw(st.lists(st.floats(allow_nan=False), max_size=5)))
    elif kind == "scalar":
        text = json.dumps(draw(st.one_of(st.integers(), st.text(max_size=5), st.none())))
    elif kind == "nested":
        text = json.dumps(draw(_JSON_VALUE))
    elif kind == "deep":
        n = draw(st.sampled_from([50, 5000, 100000]))
        text = "[" * n + "]" * n
    elif kind == "empty":
        text = ""
    elif kind == "binary":
        p.write_bytes(draw(st.binary(max_size=40)))
        return str(p)
    else:   # a tune result whose best is not an object
        text = json.dumps({"best": draw(_JSON_VALUE)})
    p.write_text(text, encoding="utf-8")
    return str(p)


# --------------------------------------------------------------------------- running and checking


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """``agclab ARGV`` in this process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as e:   # argparse: usage errors
            code = e.code if isinstance(e.code, int) else 2
    return code, out.getvalue(), err.getvalue()


def check_answer(code: int, out: str, err: str, argv) -> None:
    assert code in (0, 2), (code, argv, err)
    assert "Traceback" not in err, (argv, err)
    if code == 2:
        lines = [ln for ln in err.strip().splitlines() if ln.strip()]
        while len(lines) > 1 and lines[-1].startswith("  "):   # the errors of a TOML file, one line each,
            lines.pop()                                        # after the line that counts them
        assert lines and ": error: " in lines[-1], (argv, err)
        assert all(": warning: " in ln for ln in lines[:-1]), (argv, err)   # one line of error
    elif "--json" in argv:
        json.loads(out)                              # strict JSON: no NaN or Infinity
        assert "NaN" not in out and "Infinity" not in out, out[:200]


_PNG_END = b"IEND" + struct.pack(">I", 0xAE426082)


def check_no_half_files(folder: Path) -> None:
    """No temporary file left; every JSON, JSONL, CSV and PNG file complete."""
    if not folder.exists():
        return
    for f in folder.rglob("*"):
        if f.is_dir():
            continue
        assert not f.name.endswith(".tmp"), f
        if f.suffix == ".json":
            json.loads(f.read_text())
        elif f.suffix == ".jsonl" and f.name != "runs.rejected.jsonl":
            for line in f.read_text().splitlines():
                json.loads(line)
        elif f.suffix == ".csv":
            import csv

            with open(f, newline="") as fh:
                widths = {len(r) for r in csv.reader(fh)}
            assert len(widths) <= 1, (f, widths)
        elif f.suffix == ".png":
            data = f.read_bytes()
            assert data.startswith(b"\x89PNG") and data.endswith(_PNG_END), f
        elif f.suffix == ".svg":
            assert f.read_text().rstrip().endswith("</svg>"), f


def sweep_one(argv: list[str], work: Path) -> None:
    code, out, err = run_cli(argv)
    event(f"exit {code}")
    if code == 2:
        event("refused by " + ("argparse" if "usage" in err or "argument" in err else "agclab"))
        if os.environ.get("SWEEP_MESSAGES"):
            event(err.strip().splitlines()[-1][:90])
    check_answer(code, out, err, argv)
    check_no_half_files(work / "out")


def _out_value(work: Path):
    """--out: a fresh folder, an existing file, a folder under a file, or an unwritable place."""
    f = work / "a-file"
    return st.sampled_from([str(work / "out"), str(work / "out"), str(work / "out" / "ü n i"), str(f),
                            str(f / "sub"), "/proc/agclab-sweep"])


def _prepare(work: Path) -> None:
    (work / "a-file").write_text("not a folder\n")


# --------------------------------------------------------------------------- the commands


def _simulate_options(work: Path):
    return [
        opt("--params", vectors()),
        opt("--params-file", params_files(work)),
        opt("--load", st.sampled_from(["step", "random", "case1", "case3", "wind", ""])),
        opt("--load-csv", csv_files(work)),
        opt("--config", toml_files(work)),
        opt("--study", st.sampled_from(["seed-paper", "two", "", "ü"])),
        opt("--seed", numbers()),
        opt("--horizon", small_or(*HORIZON)),
        opt("--dt", st.sampled_from(DT)),
        opt("--substeps", st.sampled_from(["1", "0", "-2", "x", "1e9", "10000000"])),
        st.tuples(st.sampled_from(["--stride", "--every"]), small_or("1", "7", "1000")),
        opt("--band", st.one_of(st.sampled_from(["2%", "5%", "abs:0.0005", "abs:-1", "abs:nan", "%", "abs:"]),
                                _TEXT)),
        opt("--N", st.sampled_from(["100", "0", "-5", "nan", "inf", "x"])),
        st.sampled_from([("--derivative", "exact"), ("--derivative", "filtered"), ("--no-saturation",),
                         ("--tune-mf",)]),
        flag("--json"), flag("--json"),
        opt("--out", _out_value(work)),
    ]


_OPTION_FLAGS = ("--derivative", "--no-saturation", "--tune-mf")


def controller_args():
    """--controller KIND [--ipfc]: mostly a built-in controller, sometimes none or junk."""
    good = st.tuples(st.just("--controller"), st.sampled_from(["i", "pi", "pid", "fpid", "none"]))
    return st.tuples(st.one_of(good, good, good, st.tuples(st.just("--controller"), st.sampled_from(CONTROLLERS)),
                               st.just(())),
                     st.sampled_from([("--ipfc",), ("--ipfc",), ()])).map(lambda t: [*t[0], *t[1]])


def _cached_structures(argv):
    """A controller option (--derivative, --no-saturation, --tune-mf) goes with --ipfc: the
    FPID and PID variants with the IPFC are those the reference tests compile, so the
    sweep makes numba compile no kernel of its own."""
    if any(a in _OPTION_FLAGS for a in argv) and "--ipfc" not in argv:
        argv.append("--ipfc")
    return argv


@SWEEP
@given(data=st.data())
def test_simulate_sweep(data):
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        _prepare(work)
        base = [*data.draw(controller_args()), "--horizon", data.draw(st.sampled_from(HORIZON))]
        argv = _cached_structures(data.draw(argv_of("simulate", _simulate_options(work), required=base)))
        sweep_one(argv, work)


def _tune_options(work: Path):
    return [
        opt("--runs", small_or("1", "2", "1000000000")),
        opt("--pop", small_or("4", "6", "1000000000")),
        opt("--generations", small_or("0", "1", "2", "1000000000")),
        opt("--seed", numbers()),
        opt("--horizon", small_or(*HORIZON)),
        opt("--dt", st.sampled_from(DT)),
        opt("--load", st.sampled_from(["step", "random", "case2", "x"])),
        opt("--load-seed", numbers()),
        opt("--load-csv", csv_files(work)),
        opt("--optimizer", st.sampled_from(["de", "pso", "ga"])),
        opt("--strategy", st.sampled_from(["rand1bin", "best1bin", "current-to-best1bin", "x"])),
        opt("--f-mode", st.sampled_from(["constant", "dither", "fuzzy", "x"])),
        opt("--pso-variant", st.sampled_from(["inertia", "constriction"])),
        opt("--max-evaluations", numbers()),
        opt("--target", numbers()),
        opt("--lockstep", small_or("1", "3")),
        opt("--workers", st.sampled_from(["1", "0", "-3", "x"])),
        opt("--robust", st.sampled_from(["Tg", "B,Tg", "all", "Q", "", "Tg,ü"])),
        opt("--robust-change", numbers()),
        opt("--aggregate", st.sampled_from(["worst", "mean", "max"])),
        flag("--no-early-termination"),
        flag("--resume"),
        flag("--json"), flag("--json"),
        opt("--out", _out_value(work)),
    ]


@SWEEP
@given(data=st.data())
def test_tune_sweep(data):
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        _prepare(work)
        src = data.draw(st.sampled_from([["--study", "seed-paper"], ["--study", "seed-paper"],
                                         ["--config", None], ["--study", "nope"]]))
        if src[1] is None:
            src = ["--config", data.draw(toml_files(work))]
        ctrl = data.draw(st.sampled_from([["--controller", "i", "--ipfc"], ["--controller", "pi", "--ipfc"],
                                          ["--controller", "none"], ["--controller", "zz"], []]))
        base = [*src, *ctrl, "--runs", data.draw(st.sampled_from(["1", "2"])), "--pop", "4", "--generations",
                data.draw(st.sampled_from(["0", "1", "2"])), "--horizon", data.draw(st.sampled_from(HORIZON))]
        argv = data.draw(argv_of("tune", _tune_options(work), required=base))
        if "--workers" not in argv:
            argv += ["--workers", "1"]      # no process pool in the sweep (test_stopping tests them)
        sweep_one(argv, work)


def _robustness_options(work: Path):
    return [
        opt("--params", vectors((3, 6, 12, 15, 21))),
        opt("--params-file", params_files(work)),
        opt("--samples", small_or("0", "3", "5", "1000000000")),
        opt("--spread", numbers()),
        opt("--changes", st.one_of(st.sampled_from(["-50,50", "-25", "-100", "1e999", ",,", "x"]),
                                   st.lists(numbers(), max_size=3).map(",".join))),
        opt("--vary", st.sampled_from(["Tg", "Tg,B", "area1.unit1.Tg", "line12.T", "zz", "a.b", "", "T"])),
        opt("--mc-seed", numbers()),
        opt("--objective", st.sampled_from(["itae", "ise", "x"])),
        opt("--load", st.sampled_from(["step", "random"])),
        opt("--seed", numbers()),
        opt("--horizon", small_or(*HORIZON)),
        opt("--dt", st.sampled_from(DT)),
        flag("--no-metrics"),
        opt("--metric-samples", small_or("0", "2", "-1")),
        opt("--band", st.sampled_from(["2%", "abs:0.001", "zz"])),
        flag("--json"), flag("--json"),
        opt("--out", _out_value(work)),
    ]


@SWEEP
@given(data=st.data())
def test_robustness_sweep(data):
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        _prepare(work)
        ctrl = data.draw(st.sampled_from([["--controller", "pi", "--ipfc"], ["--controller", "fpid", "--ipfc"],
                                          ["--controller", "i", "--ipfc"], ["--controller", "pi"],
                                          ["--controller", "zz"], []]))
        base = [*ctrl, "--horizon", data.draw(st.sampled_from(HORIZON))]
        argv = data.draw(argv_of("robustness", _robustness_options(work), required=base))
        if "--samples" not in argv:
            argv += ["--samples", "4"]       # not the default 10,000 plants
        sweep_one(argv, work)


def _linear_options(work: Path):
    return [
        opt("--params", vectors()),
        opt("--params-file", params_files(work)),
        opt("--config", toml_files(work)),
        opt("--study", st.sampled_from(["seed-paper", "", "ü"])),
        flag("--json"), flag("--json"),
    ]


@SWEEP
@given(data=st.data())
def test_linear_sweep(data):
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        _prepare(work)
        sweep_one(data.draw(argv_of("linear", _linear_options(work), required=data.draw(controller_args()))),
                  work)


# --------------------------------------------------------------------------- compare


@pytest.fixture(scope="module")
def two_studies(tmp_path_factory):
    base = tmp_path_factory.mktemp("sweep-studies")
    for name, seed in (("a", "1"), ("b", "2")):
        code, out, err = run_cli(["tune", "--study", "seed-paper", "--controller", "i", "--ipfc", "--runs", "3",
                                  "--pop", "4", "--generations", "1", "--horizon", "0.5", "--seed", seed,
                                  "--workers", "1", "--out", str(base / name), "--json"])
        assert code == 0, err
    return base


def _damage_study(draw, folder: Path) -> None:
    for _ in range(draw(st.sampled_from([0, 1, 1, 1, 2, 3]))):
        what = draw(st.sampled_from(["truncate-line", "garbage-line", "foreign"] * 3 + [
            "empty-runs", "no-runs", "bad-header", "header-list", "no-header", "binary", "duplicate",
            "folder-runs"]))
        runs, head = folder / "runs.jsonl", folder / "study.json"
        lines = runs.read_text(errors="replace").splitlines() if runs.is_file() else []
        if what == "truncate-line" and lines:
            i = draw(st.integers(0, len(lines) - 1))
            lines[i] = lines[i][: draw(st.integers(0, len(lines[i])))]
        elif what == "garbage-line":
            lines.insert(draw(st.integers(0, len(lines))), draw(_TEXT))
        elif what == "foreign" and lines:
            rec = json.loads(lines[0]) if lines[0].startswith("{") and lines[0].endswith("}") else {}
            rec[draw(st.sampled_from(["seed", "optimizer", "run", "settings", "objective", "params"]))] = \
                draw(_JSON_VALUE)
            lines.append(json.dumps(rec))
        elif what == "duplicate" and lines:
            lines.append(lines[-1])
        elif what == "empty-runs":
            lines = []
        elif what == "no-runs" and runs.is_file():
            runs.unlink()
            continue
        elif what == "bad-header" and head.is_file():
            head.write_text(head.read_text(errors="replace")[: draw(st.integers(0, 50))])
        elif what == "header-list" and head.is_file():
            head.write_text("[1, 2]")
        elif what == "no-header" and head.is_file():
            head.unlink()
        elif what == "binary":
            if not runs.is_dir():
                runs.write_bytes(draw(st.binary(max_size=60)))
            continue
        elif what == "folder-runs":
            if runs.is_file():
                runs.unlink()
            runs.mkdir(exist_ok=True)
            continue
        if not runs.is_dir():
            runs.write_text("".join(ln + "\n" for ln in lines))


@SWEEP
@given(data=st.data())
def test_compare_sweep(two_studies, data):
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        _prepare(work)
        dirs = []
        for name in ("a", "b"):
            kind = data.draw(st.sampled_from(["study"] * 5 + ["missing", "file", "empty"]))
            d = work / name
            if kind == "study":
                shutil.copytree(two_studies / name, d)
                _damage_study(data.draw, d)
            elif kind == "file":
                d.write_text("x")
            elif kind == "empty":
                d.mkdir()
            dirs.append(str(d))
        extra = data.draw(st.lists(st.one_of(flag("--json"), opt("--alpha", numbers())), max_size=2))
        argv = ["compare", *dirs] + [str(x) for item in extra for x in item]
        code, out, err = run_cli(argv)
        check_answer(code, out, err, argv)
        event(f"exit {code}")
        for d in dirs if code == 0 else ():
            p = Path(d)    # both studies were read: damaged lines were moved aside
            for line in (p / "runs.jsonl").read_text().splitlines():
                if line.strip():        # blank lines are no records, and harmless
                    json.loads(line)


# =========================================================================== strata with an oracle
#
# The sweeps above check only that every answer is well formed (exit 0 or 2, one line,
# no half-written file): with every command refused they would still pass.  Below, each
# example is drawn from one of two strata with an oracle of its own:
#
# * VALID: options that must succeed: exit 0, nothing on stderr but warnings, and a
#   result (strict JSON with the expected keys and the values the options asked for);
# * INVALID: a valid command with exactly one option made bad; it must exit 2 with one
#   line of error that names that option (its name without the dashes, ``_`` read as
#   ``-``; a TOML key by its table and key), no traceback, and before any kernel is
#   built: ``agclab.simulate.get_kernels`` raises in this stratum, so a check that comes
#   after the expensive part fails the test (a user would wait for a whole simulation,
#   or a cold numba compile, to be told of a typo).
#
# Every example of the valid stratum is counted: the share that exited 0 must be 100 %
# and the test asserts it drew at least ``MIN_VALID`` of them.  Structures: the valid
# stratum uses only those the rest of the suite compiles (seed-paper with I, PI, PID,
# FPID, with and without the IPFC; seed-paper-res with PI + IPFC, its storage out or
# limited; an SMES or an RFB on ACE in every area), horizons of 1 or 2 s; FOPID, TID,
# PIDN and FPID3 appear in the invalid stratum (refused before compiling) and in
# ``linear`` (no kernel: the state matrix is built in Python), and benchmark-optimizers
# in one fixed example.

STRATA = settings(max_examples=int(os.environ.get("STRATA_EXAMPLES", "30")), deadline=None,
                  derandomize=not os.environ.get("SWEEP_RANDOM"), database=None,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                         HealthCheck.data_too_large])
MIN_VALID = 10          # valid examples each stratum test must have drawn (and all exit 0)
CATALOGUE = ["fopid", "tid", "pidn", "fpid3"]
RES_DOC = tomllib.loads((ROOT / "src/agclab/data/seed-paper-res.toml").read_text())


def _layout_names(study: str, controller: str, ipfc: bool) -> tuple[str, ...]:
    from agclab import load_builtin
    from agclab.compiled import compile_system
    from agclab.controllers import controller_spec

    return compile_system(load_builtin(study), controller_spec(controller), facts=ipfc).layout.names


#: (argv, study, controller, ipfc, what the params' names must show)
SIM_STRUCTURES = [
    *[(["--study", "seed-paper", "--controller", c, *(["--ipfc"] if f else [])], "seed-paper", c, f, "plain")
      for c, f in (("i", False), ("i", True), ("pi", False), ("pi", True), ("pid", True), ("fpid", True))],
    (["--study", "seed-paper-res", "--controller", "pi", "--ipfc"], "seed-paper-res", "pi", True, "rfb"),
    (["--study", "seed-paper-res", "--controller", "pi", "--ipfc", "--storage", "none", "--no-sources"],
     "seed-paper-res", "pi", True, "none"),
    (["--study", "seed-paper-res", "--controller", "pi", "--ipfc", "--storage-pmax", "0"],
     "seed-paper-res", "pi", True, "rfb"),
    (["--study", "seed-paper", "--controller", "pi", "--ipfc", "--storage", "smes"], "seed-paper", "pi", True,
     "smes"),
    (["--study", "seed-paper", "--controller", "pi", "--ipfc", "--storage", "rfb", "--storage-input", "ace",
      "--storage-pmax", "0.01"], "seed-paper", "pi", True, "rfb"),
]
_LOADS_OK = ["step", "random", "case1", "case2", "case3"]


@st.composite
def valid_simulate(draw):
    """A simulate command that must succeed, and what its JSON must say."""
    argv0, study, ctrl, ipfc, plant = draw(st.sampled_from(SIM_STRUCTURES))
    horizon = draw(st.sampled_from(["1", "2"]))
    argv = ["simulate", *argv0, "--horizon", horizon, "--json"]
    expect = {"system": study, "controller": ctrl, "ipfc": ipfc, "horizon": float(horizon), "plant": plant}
    if draw(st.booleans()):
        load = draw(st.sampled_from(_LOADS_OK))
        argv += ["--load", load, "--seed", str(draw(st.integers(0, 10**6)))]
    if draw(st.booleans()):
        argv += ["--band", draw(st.sampled_from(["2%", "5%", "abs:0.0005"]))]
    if draw(st.booleans()):
        argv += [draw(st.sampled_from(["--stride", "--every"])), str(draw(st.sampled_from([1, 7, 50])))]
    if plant == "plain" and draw(st.booleans()):
        names = _layout_names(study, ctrl, ipfc)
        vals = [draw(st.floats(0.05, 1.0)) for _ in names]
        argv += ["--params", ",".join(repr(v) for v in vals)]
        expect["params"] = dict(zip(names, vals))
    return argv, expect


def check_valid(code, out, err, argv) -> dict:
    assert code == 0, (argv, err)
    assert all(": warning: " in ln for ln in err.strip().splitlines() if ln.strip()), (argv, err)
    assert "NaN" not in out and "Infinity" not in out
    return json.loads(out)


def check_simulate_doc(doc, expect, argv) -> None:
    from agclab.objectives import NAMES

    for k in ("system", "controller", "ipfc", "horizon"):
        assert doc[k] == expect[k], (k, doc[k], argv)
    assert set(doc["objectives"]) == set(NAMES)
    if doc["stable"]:
        assert all(isinstance(v, float) and v >= 0.0 for v in doc["objectives"].values()), doc["objectives"]
    names = list(doc["params"])
    plant = expect["plant"]
    if plant in ("rfb", "smes"):
        assert any(n.startswith(plant) for n in names), names
    elif plant == "none":
        assert names == list(_layout_names("seed-paper", "pi", True)), names   # storage and sources out
    if "params" in expect:
        assert doc["params"] == expect["params"]


class Tally:
    """Counts of a stratum's examples (hypothesis calls the inner test once per example):
    the floor on the examples drawn, and every one of them a success."""

    def __init__(self):
        self.drawn = 0
        self.ok = 0

    def check(self, name: str) -> None:
        assert self.drawn >= MIN_VALID, (name, self.drawn)
        assert self.ok == self.drawn, (name, self.ok, self.drawn)


def test_simulate_valid_stratum():
    t = Tally()

    @STRATA
    @given(data=st.data())
    def one(data):
        argv, expect = data.draw(valid_simulate())
        t.drawn += 1
        code, out, err = run_cli(argv)
        check_simulate_doc(check_valid(code, out, err, argv), expect, argv)
        t.ok += 1

    one()
    t.check("simulate")


# ---- the invalid stratum: one bad option each


_FLAGS = ("--ipfc", "--no-sources", "--json", "--tune-mf", "--no-saturation", "--no-early-termination",
          "--no-svg", "--resume")


def _drop(argv, name):
    """``argv`` without option ``name`` (and its value)."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] == name:
            i += 1 if name in _FLAGS else 2
            continue
        out.append(argv[i])
        i += 1
    return out


def _set(argv, name, *values):
    """``argv`` with option ``name`` given ``values`` (any earlier occurrence removed)."""
    return _drop(argv, name) + [name, *values]


def _toml_bad(folder: Path, what: str) -> tuple[str, str]:
    """seed-paper-res with one bad [[storage]] / [[sources]] / top-level key: (path, token)."""
    d = json.loads(json.dumps(RES_DOC))
    token = {
        # entries are named 1-based with their name (docs/toml.md, "Error messages")
        "storage-key": "storage[1] (rfb1)", "storage-kind": "storage[2].kind",
        "storage-area": "storage[1] (rfb1).area", "storage-K": "storage[3] (rfb3).K",
        "storage-Pmax": "storage[1] (rfb1).Pmax", "sources-penetration": "sources[1] (wind1).penetration",
        "sources-model": "sources[2] (pv1).series.model", "sources-key": "sources[1] (wind1)",
        "sources-tau": "sources[1] (wind1).series.tau", "top-key": "storag"}[what]
    if what == "storage-key":
        d["storage"][0]["Kx"] = 1.0
    elif what == "storage-kind":
        d["storage"][1]["kind"] = "flywheel"
    elif what == "storage-area":
        d["storage"][0]["area"] = "area9"
    elif what == "storage-K":
        d["storage"][2]["K"] = -1.0
    elif what == "storage-Pmax":
        d["storage"][0]["Pmax"] = "big"
    elif what == "sources-penetration":
        d["sources"][0]["penetration"] = -0.1
    elif what == "sources-model":
        d["sources"][1]["series"]["model"] = "zz"
    elif what == "sources-key":
        d["sources"][0]["bogus"] = 1
    elif what == "sources-tau":
        d["sources"][0]["series"]["tau"] = 0.0
    else:
        d["storag"] = []
    p = folder / f"bad-{what}.toml"
    p.write_text(to_toml(d), encoding="utf-8")
    return str(p), token


_TOML_BAD = ["storage-key", "storage-kind", "storage-area", "storage-K", "storage-Pmax", "sources-penetration",
             "sources-model", "sources-key", "sources-tau", "top-key"]

#: one bad option of simulate: (option, values, the token the error must contain)
_SIM_BAD = [
    ("--horizon", ["-1"], "horizon"), ("--horizon", ["0"], "horizon"), ("--horizon", ["nan"], "horizon"),
    ("--horizon", ["x"], "horizon"), ("--horizon", ["1.005"], "horizon"),
    ("--dt", ["0"], "dt"), ("--dt", ["-0.01"], "dt"), ("--substeps", ["0"], "substeps"),
    ("--stride", ["0"], "stride"), ("--controller", ["zz"], "controller"),
    ("--controller", ["examples/nope.py:X"], "nope.py"),
    ("--params", ["1,x,2"], "params"), ("--params", ["1,2"], "params"), ("--params", ["nan"], "params"),
    ("--load", ["wind"], "load"), ("--band", ["zz"], "band"), ("--band", ["abs:"], "band"),
    ("--storage", ["flywheel"], "storage"), ("--storage-pmax", ["-1"], "storage-pmax"),
    ("--storage-pmax", ["nan"], "storage-pmax"), ("--storage-input", ["speed"], "storage-input"),
    ("--study", ["nope"], "nope"), ("--N", ["-5"], "N"), ("--derivative", ["x"], "derivative"),
]


def check_refused(code, out, err, argv, token) -> None:
    assert code == 2, (argv, code, out[:200], err)
    assert "Traceback" not in err, (argv, err)
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert lines and ": error: " in lines[-1], (argv, err)
    assert all(": warning: " in ln for ln in lines[:-1]), (argv, err)
    msg = lines[-1].split(": error: ", 1)[1].replace("_", "-")
    assert token.replace("_", "-") in msg, f"{argv}: the error does not name {token!r}: {lines[-1]}"


@pytest.fixture
def no_kernels(monkeypatch):
    """A refusal must come before any kernel is built (see the section's comment)."""
    import agclab.simulate as sim

    def refuse(*a, **k):
        raise AssertionError("an invalid command reached the simulator's kernels")

    monkeypatch.setattr(sim, "get_kernels", refuse)


#: the catalogue's controllers with a bad option: refused before their (slow) compile
_CAT_BAD = [("--horizon", ["-1"], "horizon"), ("--dt", ["0"], "dt"), ("--params", ["1,2"], "params"),
            ("--storage", ["flywheel"], "storage"), ("--storage-pmax", ["-1"], "storage-pmax"),
            ("--stride", ["0"], "stride"), ("--tune-mf", [], "tune-mf"), ("--band", ["zz"], "band")]
_COMBOS = [(["--storage", "none", "--storage-input", "ace"], "storage-input"),
           (["--storage", "none", "--storage-pmax", "0.1"], "storage-pmax")]
#: every bad option is tried (parametrized), each on a few valid commands hypothesis draws
SIM_INVALID = ([("option", b) for b in _SIM_BAD] + [("toml", w) for w in _TOML_BAD]
               + [("combo", c) for c in _COMBOS]
               + [("catalogue", (c, b)) for c in CATALOGUE for b in _CAT_BAD
                  if not (c == "fpid3" and b[0] == "--tune-mf")])
FEW = settings(STRATA, max_examples=int(os.environ.get("STRATA_INVALID_EXAMPLES", "3")))


def _case_id(case):
    kind, what = case
    if kind == "option":
        return f"{what[0]}={' '.join(what[1])}"
    if kind == "catalogue":
        return f"{what[0]}:{what[1][0]}={' '.join(what[1][1])}"
    if kind == "combo":
        return " ".join(what[0])
    return f"toml:{what}"


@pytest.mark.parametrize("case", SIM_INVALID, ids=[_case_id(c) for c in SIM_INVALID])
@FEW
@given(data=st.data())
def test_simulate_invalid_stratum(case, data, no_kernels, tmp_path_factory):
    argv, _ = data.draw(valid_simulate())
    kind, what = case
    if kind in ("option", "catalogue"):
        if kind == "catalogue":
            ctrl, (name, values, token) = what
            argv = _set(_drop(argv, "--params"), "--controller", ctrl)
        else:
            name, values, token = what
        if name in ("--N", "--derivative"):
            argv = _set(_set(argv, "--controller", "pid"), "--ipfc")
        if name in ("--storage-input", "--storage-pmax"):   # a device in the loop: the value is checked
            argv = _set(argv, "--storage", "rfb")
        argv = _set(argv, name, *values)
    elif kind == "toml":
        path, token = _toml_bad(tmp_path_factory.mktemp("bad"), what)
        for name in ("--study", "--storage", "--storage-input", "--storage-pmax", "--no-sources", "--params"):
            argv = _drop(argv, name)
        argv = _set(argv, "--config", path)
    else:
        (o1, v1, o2, v2), token = what
        argv = _set(_set(argv, o1, v1), o2, v2)
    code, out, err = run_cli(argv)
    check_refused(code, out, err, argv, token)


# ---- tune

_TUNE_OPT = [("de", False), ("pso", False), ("cma", True), ("nevergrad:TwoPointsDE", True),
             ("nevergrad:CMA", True), ("pymoo:GA", True), ("pymoo:DE", True)]


@st.composite
def valid_tune(draw, work: Path):
    ctrl = draw(st.sampled_from(["i", "pi"]))
    runs = draw(st.integers(1, 2))
    argv = ["tune", "--study", "seed-paper", "--controller", ctrl, "--ipfc", "--runs", str(runs), "--pop", "4",
            "--horizon", "1", "--workers", "1", "--json", "--seed", str(draw(st.integers(0, 10**6))),
            "--out", str(work / "out")]
    mo = draw(st.integers(0, 4)) == 0
    if mo:
        label, per_run = draw(st.sampled_from(["pymoo:NSGA2", "pymoo:SPEA2"])), 8
        argv += ["--optimizer", label, "--objectives", "itae,effort", "--max-evaluations", "8"]
    else:
        label, asktell = draw(st.sampled_from(_TUNE_OPT))
        argv += ["--optimizer", label]
        if asktell:
            per_run = draw(st.sampled_from([4, 8]))
            argv += ["--max-evaluations", str(per_run)]
        else:
            g = draw(st.integers(0, 1))
            per_run = 4 * (g + 1)
            argv += ["--generations", str(g)]
    return argv, {"optimizer": label, "runs": runs, "evaluations": runs * per_run, "controller": ctrl, "mo": mo}


def test_tune_valid_stratum(tmp_path_factory):
    t = Tally()

    @STRATA
    @given(data=st.data())
    def one(data):
        work = tmp_path_factory.mktemp("tune")
        argv, expect = data.draw(valid_tune(work))
        t.drawn += 1
        code, out, err = run_cli(argv)
        doc = check_valid(code, out, err, argv)
        assert doc["optimizer"] == expect["optimizer"] and doc["evaluations"] == expect["evaluations"], (doc, argv)
        names = list(_layout_names("seed-paper", expect["controller"], True))
        if expect["mo"]:
            assert {"pareto", "knee", "objectives"} <= set(doc)
        else:
            assert sorted(doc["best"]["params"]) == sorted(names)
            assert doc["summary"]["n"] == expect["runs"]
            assert doc["best"]["objective"] == doc["summary"]["best"]
            # a tiny budget may find no stable best: then it is said (null, no best.json)
            if doc["best"]["stable"]:
                assert doc["best"]["objective"] >= 0.0 and (work / "out" / "best.json").exists()
            else:
                assert doc["best"]["objective"] is None and not (work / "out" / "best.json").exists()
        lines = [ln for ln in (work / "out" / "runs.jsonl").read_text().splitlines() if ln.strip()]
        assert len(lines) == expect["runs"]
        t.ok += 1

    one()
    t.check("tune")


_TUNE_BAD = [
    ("--runs", ["0"], "runs"), ("--pop", ["0"], "pop"), ("--horizon", ["-1"], "horizon"), ("--dt", ["0"], "dt"),
    ("--optimizer", ["zz"], "optimizer"), ("--optimizer", ["nevergrad:Nope"], "nevergrad:Nope"),
    ("--optimizer", ["pymoo:NelderMead"], "pymoo:NelderMead"), ("--optimizer", ["nevergrad:"], "nevergrad:"),
    ("--objectives", ["itae,zz"], "objectives"), ("--objective", ["zz"], "objective"),
    ("--max-evaluations", ["2"], "max-evaluations"), ("--storage", ["zz"], "storage"),
    ("--storage-pmax", ["-1"], "storage-pmax"), ("--robust", ["zz"], "robust"), ("--load", ["x"], "load"),
    ("--controller", ["zz"], "controller"), ("--study", ["nope"], "nope"), ("--workers", ["0"], "workers"),
]


@pytest.mark.parametrize("bad", _TUNE_BAD + [("catalogue", c) for c in CATALOGUE],
                         ids=[f"{b[0]}={' '.join(b[1])}" for b in _TUNE_BAD] + [f"{c}:--runs=0" for c in CATALOGUE])
@FEW
@given(data=st.data())
def test_tune_invalid_stratum(bad, data, no_kernels, tmp_path_factory):
    work = tmp_path_factory.mktemp("tune-bad")
    argv, expect = data.draw(valid_tune(work))
    if bad[0] == "catalogue":
        argv, token = _set(_set(argv, "--controller", bad[1]), "--runs", "0"), "runs"
    else:
        name, values, token = bad
        if name == "--optimizer":
            argv = _drop(_drop(argv, "--objectives"), "--generations")
            argv = _set(argv, "--max-evaluations", "8")
        if name == "--max-evaluations":
            argv = _set(_drop(_drop(argv, "--objectives"), "--generations"), "--optimizer", "de")
        if name == "--objective":
            argv = _drop(argv, "--objectives")
        if name == "--storage-pmax":
            argv = _set(argv, "--storage", "rfb")
        argv = _set(argv, name, *values)
    code, out, err = run_cli(argv)
    check_refused(code, out, err, argv, token)
    assert not (work / "out").exists()       # nothing written for a refused command


def test_tune_two_objectives_with_a_single_objective_optimiser_is_refused(no_kernels, tmp_path):
    code, out, err = run_cli(["tune", "--study", "seed-paper", "--controller", "pi", "--ipfc", "--objectives",
                              "itae,effort", "--optimizer", "de", "--runs", "1", "--horizon", "1",
                              "--out", str(tmp_path / "o")])
    check_refused(code, out, err, ["tune"], "objectives")


# ---- linear (no kernel: every catalogue controller and storage kind in the valid stratum)

_LINEAR_STORAGE = [[], ["--storage", "none"], ["--storage", "bess"], ["--storage", "smes"], ["--storage", "ces"],
                   ["--storage", "bess", "--storage-input", "ace"]]


@st.composite
def valid_linear(draw):
    ctrl = draw(st.sampled_from(["i", "pi", "pid", "fopid", "tid", "pidn"]))
    ipfc = draw(st.booleans())
    study = draw(st.sampled_from(["seed-paper", "seed-paper", "two-area-nonreheat"])) if not ipfc else "seed-paper"
    argv = ["linear", "--study", study, "--controller", ctrl, *(["--ipfc"] if ipfc else []),
            *draw(st.sampled_from(_LINEAR_STORAGE)), "--json"]
    expect = {"system": study, "controller": ctrl, "ipfc": ipfc}
    if draw(st.booleans()) and "--storage" not in argv:
        names = _layout_names(study, ctrl, ipfc)
        vals = [draw(st.floats(0.05, 0.9)) for _ in names]
        argv += ["--params", ",".join(repr(v) for v in vals)]
        expect["params"] = dict(zip(names, vals))
    return argv, expect


def test_linear_valid_stratum():
    t = Tally()

    @STRATA
    @given(data=st.data())
    def one(data):
        argv, expect = data.draw(valid_linear())
        t.drawn += 1
        code, out, err = run_cli(argv)
        doc = check_valid(code, out, err, argv)
        for k in ("system", "controller", "ipfc"):
            assert doc[k] == expect[k], (k, doc[k], argv)
        re = [z[0] for z in doc["eigenvalues"]]
        assert len(re) == len(doc["states"]) and len(doc["damping"]) == len(re)
        # the spectral abscissa: the largest real part of an eigenvalue that is not one of the
        # conserved quantities' zeros (|lambda| <= 1e-9 x the matrix's scale; a zero measures
        # ~1e-15 here, a mode 1e-3 and more, so 1e-6 separates them)
        nonzero = [z[0] for z in doc["eigenvalues"] if math.hypot(z[0], z[1]) > 1e-6]
        assert doc["spectral_abscissa"] == max(nonzero)
        assert doc["stable"] == (max(nonzero) < 0.0)
        if "params" in expect:
            assert doc["params"] == expect["params"]
        if "--storage" in argv and argv[argv.index("--storage") + 1] != "none":
            kind = argv[argv.index("--storage") + 1]
            assert any(s.startswith(kind) for s in doc["states"]), doc["states"]
        t.ok += 1

    one()
    t.check("linear")


_LINEAR_BAD = [
    ("--controller", ["fpid"], "FPID"), ("--controller", ["fpid3"], "fpid3"), ("--controller", ["zz"], "controller"),
    ("--params", ["1,2"], "params"), ("--params", ["a,b"], "params"), ("--storage", ["flywheel"], "storage"),
    ("--storage-input", ["speed"], "storage-input"), ("--storage-pmax", ["-1"], "storage-pmax"),
    ("--study", ["nope"], "nope"), ("--study", ["seed-paper-res"], "rfb"),   # RFB limiter: nonlinear
]


@pytest.mark.parametrize("bad", _LINEAR_BAD, ids=[f"{b[0]}={b[1][0]}" for b in _LINEAR_BAD])
@FEW
@given(data=st.data())
def test_linear_invalid_stratum(bad, data):
    argv, _ = data.draw(valid_linear())
    name, values, token = bad
    argv = _drop(argv, "--params") if name != "--params" else argv
    if name in ("--storage-input", "--storage-pmax"):
        argv = _set(argv, "--storage", "bess")
    if name == "--study":
        argv = _drop(argv, "--storage")
    argv = _set(argv, name, *values)
    code, out, err = run_cli(argv)
    check_refused(code, out, err, argv, token)


# ---- studies, benchmark-optimizers, catalogue-study, reproduce


def test_studies_lists_every_built_in_file():
    code, out, err = run_cli(["studies", "--json"])
    doc = check_valid(code, out, err, ["studies"])
    names = sorted(s["name"] for s in doc["studies"])
    assert names == sorted(p.stem for p in (ROOT / "src/agclab/data").glob("*.toml"))
    code, out, err = run_cli(["studies"])
    assert code == 0 and sorted(ln.split()[0] for ln in out.splitlines() if ln.strip()) == names
    check_refused(*run_cli(["studies", "--bogus"]), ["studies", "--bogus"], "bogus")


def test_benchmark_optimizers_small_run(tmp_path):
    out_dir = tmp_path / "bench"
    argv = ["benchmark-optimizers", "--study", "seed-paper", "--controller", "i", "--ipfc", "--optimizers",
            "de,cma,pymoo:GA", "--runs", "2", "--max-evaluations", "8", "--pop", "4", "--horizon", "1",
            "--workers", "1", "--no-svg", "--out", str(out_dir)]
    code, out, err = run_cli(argv)
    assert code == 0, err
    res = json.loads((out_dir / "benchmark.json").read_text())
    text = json.dumps(res)
    for label in ("de", "cma", "pymoo:GA"):
        assert f'"{label}"' in text
    for f in ("report.html", "report.md", "results.json"):
        assert (out_dir / f).is_file()
    check_no_half_files(out_dir)


_STUDY_BAD = {
    "benchmark-optimizers": [("--optimizers", ["de,zz"], "optimizer"), ("--runs", ["0"], "runs"),
                             ("--max-evaluations", ["2"], "max-evaluations"), ("--alpha", ["2"], "alpha"),
                             ("--horizon", ["-1"], "horizon"), ("--pop", ["0"], "pop")],
    "catalogue-study": [("--runs", ["0"], "runs"), ("--horizon", ["-1"], "horizon"), ("--alpha", ["2"], "alpha"),
                        ("--pop", ["0"], "pop"), ("--generations", ["-1"], "generations"), ("--dt", ["0"], "dt")],
    "reproduce": [("--runs", ["-1"], "runs"), ("--pop", ["0"], "pop"), ("--structures", ["zz"], "structures"),
                  ("--generations", ["-1"], "generations")],
    "standards-study": [("--runs", ["0"], "runs"), ("--horizon", ["-1"], "horizon"), ("--horizon", ["119"], "horizon"),
                        ("--alpha", ["2"], "alpha"), ("--pop", ["0"], "pop"), ("--generations", ["-1"], "generations"),
                        ("--dt", ["0"], "dt"), ("--agc-periods", ["0.013"], "agc-periods"),
                        ("--agc-periods", ["nan"], "agc-periods"), ("--agc-periods", [","], "agc-periods"),
                        ("--epsilon1", ["-1"], "epsilon1"), ("--epsilon10", ["0"], "epsilon10"),
                        ("--load-seed", ["-1"], "load-seed")],
}
_STUDY_BASE = {
    "benchmark-optimizers": ["--study", "seed-paper", "--controller", "i", "--ipfc", "--optimizers", "de,cma",
                             "--runs", "2", "--max-evaluations", "8", "--pop", "4", "--horizon", "1",
                             "--workers", "1", "--no-svg"],
    "catalogue-study": ["--quick", "--runs", "1", "--pop", "4", "--generations", "0", "--horizon", "1",
                        "--workers", "1", "--no-svg", "--no-progress"],
    "reproduce": ["--quick", "--runs", "1", "--pop", "4", "--generations", "0", "--workers", "1", "--no-svg",
                  "--no-progress"],
    "standards-study": ["--quick", "--runs", "1", "--pop", "4", "--generations", "0", "--horizon", "120",
                        "--agc-periods", "2", "--workers", "1", "--no-svg", "--no-progress"],
}
_STUDY_CASES = [(cmd, b) for cmd, bs in _STUDY_BAD.items() for b in bs]


@pytest.mark.parametrize("cmd,bad", _STUDY_CASES, ids=[f"{c}:{b[0]}={b[1][0]}" for c, b in _STUDY_CASES])
def test_study_commands_refuse_one_bad_option(cmd, bad, no_kernels, tmp_path):
    # the valid command is too expensive for the suite (catalogue-study and reproduce
    # compile the FOPID/TID kernels cold and tune several configurations; tests of
    # their own run them); each bad option must be refused before any of that
    name, values, token = bad
    argv = [cmd, *_set(_STUDY_BASE[cmd], name, *values), "--out", str(tmp_path / "o")]
    code, out, err = run_cli(argv)
    check_refused(code, out, err, argv, token)
    assert not (tmp_path / "o").exists()
