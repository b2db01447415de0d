"""The examples of README.md and docs/*.md run (issue 12, item 7), as python-control runs
its docstring examples.

Each Markdown file's fenced blocks are taken in order:

* ``python`` blocks run one after another in one namespace per file (a later block may use
  what an earlier one defined), in a fresh working folder, with ``examples/`` on
  ``sys.path``.  Simulated horizons are cut to 2 s (``simulate_population``,
  ``simulate_trajectories`` and ``build_problem`` in this process) and studies to 2 runs
  of at most 300 evaluations in this process (``run_study``): the examples are checked for running, not for their numbers, which the
  other tests check;
* ``toml`` blocks are loaded with ``agclab.load_system`` (each must be a whole system);
* ``sh`` blocks: every ``agclab ...`` command runs in-process (``agclab.cli.main``) in that
  file's working folder, in order (a ``compare`` reads the folders an earlier ``tune``
  wrote) and must exit with status 0.  Budgets are cut the same way for every command:
  ``tune`` runs 2 runs of NP 6 x 2 generations over 5 s in this process (a budget of
  evaluations for the other optimisers), ``benchmark-optimizers`` 2 runs of 60
  evaluations per optimiser over 5 s, ``robustness`` 20 Monte Carlo plants over 5 s, ``network``
  10 s on both models instead of 60 (one ``--controller`` run of kundur: 15.5 s for 60 s
  simulated, 8.7 s for 10 s; tests/test_network.py checks the numbers).  The files a command names but no example writes are
  stand-ins made here: ``my-system.toml`` and ``my.toml`` (the built-in study's TOML),
  ``loads.csv`` (a three-area series), ``best.json`` and ``run.json`` (named
  parameters); a shortened ``tune`` that found no stable best or no front point that
  settles (and so wrote no ``best.json``) gets its lowest candidate (or the front's first
  point) as a stand-in ``best.json``.  ``python -m agclab ARGS`` runs as ``agclab ARGS``, and
  ``python -m agclab.X ARGS`` runs module X's ``__main__`` in this process.  A benchmark's
  or tool's command (``python benchmarks/x.py ...``, ``python tools/x.py ...``) is not run
  here (a benchmark's full run takes minutes): test_documented_options_in_help runs its
  ``--help``.  Installation and build steps (``make``, ``pip``, ``python3 -m venv``,
  ``mkdocs``) are run by CI itself (``make test``, ``make docs``).  Any other line fails the
  test: a new kind of command is classified (``classify``) or its block marked;
* ``text`` blocks (diagrams, synopses, printed output) are not run.

A block preceded by ``<!-- doc-test: skip: REASON -->`` is not run, and ``SKIP_COMMANDS``
lists the commands left out, each with its reason (the long ones: a full ``agclab
reproduce`` takes minutes, ``--quick`` a minute and ``tests/test_report_browser.py`` runs
it).

The doc commands (issue 19, item 9; docs/testing.md, "Doc commands"):

* every ``benchmarks/x.py``, ``tools/x.py`` and ``python -m agclab.X`` command of the docs
  (shell lines, marked blocks included, and inline code spans with a Python before the
  script or options after it): its ``--help`` exits 0 in this process, its usage names it,
  and it lists each ``--option`` the doc gives it; only ``--help``, since a benchmark's full
  run is too slow for the tests;
* every ``benchmarks/x.py`` and ``tools/x.py`` the docs name exists;
* a ``text`` block marked ``<!-- doc-test: output: agclab ... -->`` is that command's output,
  line by line (``agclab studies`` in docs/catalogue.md), and that page's table of built-in
  studies names the studies ``agclab studies`` lists;
* README.md's "Command line" block uses every command ``agclab --help`` lists and no other,
  and the synopses (``text`` blocks starting ``agclab COMMAND``) give only options that
  command's ``--help`` lists.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import io
import json
import re
import runpy
import shlex
import shutil
import sys
from pathlib import Path

import pytest

import agclab as ag
import agclab.simulate as agsim
import agclab.tuning.problem as agprob
from agclab.cli import main

ROOT = Path(__file__).resolve().parents[1]
FILES = ["README.md"] + sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md"))
SHORT = 2.0
#: evaluations per run of a study in a Python example (run_study)
BUDGET = 300

#: commands (matched by their start) that are not run, and why
SKIP_COMMANDS = {
    "agclab reproduce --quick": "takes about a minute; tests/test_report_browser.py runs it and opens its report",
    "agclab reproduce": "the full study takes minutes (docs/full-study.md); test_reproduce.py runs it on a tiny budget",
    "agclab catalogue-study": "the full study takes most of an hour (docs/catalogue-study.md); "
                              "tests/test_catalogue_study.py runs --quick and opens its report",
    "agclab standards-study": "needs --horizon >= 120 s (the doc test cuts horizons to 2 s) and takes minutes; "
                              "tests/test_standards_study.py runs --quick --horizon 600",
    "agclab tune --config mixed.toml": "needs the reader's mixed.toml (docs/components.md shows its [[areas]] "
                                       "tables); tests/test_mixed_controllers.py tunes mixed controllers",
    "agclab tune --study seed-paper --controller pi --ipfc --load regulation --horizon 600 --agc-period 2":
        "tuned on CPS1, which needs --horizon >= 120 s, and the doc test cuts horizons to 2-5 s; "
        "tests/test_tune_standards.py runs a 150 s case",
    "agclab network --case kundur --rank i,pi,pid,fpid --rank-params": "needs the reader's tune folders "
        "out/tune_pid and out/tune_fpid; the ranking without --rank-params runs on the line before, "
        "tests/test_network.py reads --rank-params",
}

_FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.S | re.M)
_SKIP = re.compile(r"<!--\s*doc-test:\s*skip:\s*(.*?)\s*-->\s*$", re.S)


def blocks(path: str):
    """(language, code, skip reason or None, line number) of each fenced block."""
    text = (ROOT / path).read_text()
    out = []
    for m in _FENCE.finditer(text):
        before = text[:m.start()].rstrip("\n").splitlines()[-2:]
        skip = None
        for ln in before:
            s = _SKIP.search(ln)
            if s:
                skip = s.group(1)
        out.append((m.group(1), m.group(2), skip, text.count("\n", 0, m.start()) + 1))
    return out


def commands(code: str):
    """The command lines of a shell block: continuations joined, comments dropped, ';' split."""
    joined = re.sub(r"\\\n\s*", " ", code)
    for line in joined.splitlines():
        line = line.split("  #")[0].split(" # ")[0].strip()
        if line.startswith("#") or not line:
            continue
        for part in re.split(r";|&&", line):
            if part.strip():
                yield part.strip()


def _set(argv: list[str], option: str, value: str) -> None:
    if option in argv:
        argv[argv.index(option) + 1] = value
    else:
        argv += [option, value]


def shortened(argv: list[str]) -> list[str]:
    """The budget cuts of the module docstring."""
    argv = list(argv)
    if argv[:1] == ["tune"]:
        for opt, val in (("--runs", "2"), ("--pop", "6"), ("--generations", "2"), ("--horizon", "5"),
                         ("--workers", "1")):
            _set(argv, opt, val)
    elif argv[:1] == ["robustness"]:
        _set(argv, "--samples", "20")
        _set(argv, "--horizon", "5")
    elif argv[:1] == ["benchmark-optimizers"]:
        for opt, val in (("--runs", "2"), ("--max-evaluations", "60"), ("--pop", "6"), ("--horizon", "5"),
                         ("--workers", "1"), ("--lockstep", "1")):
            _set(argv, opt, val)
    elif argv[:1] == ["network"] and "--export-toml" not in argv:
        _set(argv, "--horizon", "10")
    return argv


def _best_stand_in(argv: list[str], work: Path) -> None:
    """A shortened ``tune`` (2 runs of NP 6 x 2 generations over 5 s) may find no stable best,
    and then writes no ``best.json`` (agclab.verdict); the commands after it that read the
    folder's ``best.json`` get the lowest candidate of its ``summary.json`` as a stand-in."""
    if argv[:1] != ["tune"] or "--out" not in argv:
        return
    out = work / argv[argv.index("--out") + 1]
    if not (out / "best.json").exists() and (out / "summary.json").exists():
        best = json.loads((out / "summary.json").read_text())["best"]
        if best and best.get("params"):
            (out / "best.json").write_text(json.dumps(best["params"]))
        elif (out / "pareto.json").exists():   # a front with no point that settles: no knee
            front = json.loads((out / "pareto.json").read_text())
            if front:
                (out / "best.json").write_text(json.dumps(front[0]["params"]))


def _stand_ins(work: Path) -> None:
    seed = ROOT / "src" / "agclab" / "data" / "seed-paper.toml"
    for name in ("my-system.toml", "my.toml"):
        shutil.copy(seed, work / name)
    (work / "loads.csv").write_text("t,PL1,PL2,PL3\n0,0.1,0.01,0.2\n10,0.05,0.0,0.1\n20,0,0,0\n")
    (work / "best.json").write_text(json.dumps({"area1.KP": 0.3, "area1.KI": 0.4}))
    (work / "run.json").write_text(json.dumps({"area1.KP": 0.5}))


@pytest.fixture
def short_horizons(monkeypatch):
    """Horizons cut to SHORT seconds in this process (see the module docstring)."""
    for mod, name in ((agsim, "simulate_population"), (agsim, "simulate_trajectories")):
        fn = getattr(mod, name)

        @functools.wraps(fn)
        def cut(*a, __fn=fn, **k):
            k["horizon"] = min(float(k.get("horizon", 50.0)), SHORT)
            return __fn(*a, **k)

        monkeypatch.setattr(mod, name, cut)
        monkeypatch.setattr(ag, name, cut)
    build = agprob.build_problem

    @functools.wraps(build)
    def cut_problem(*a, **k):
        k["horizon"] = min(float(k.get("horizon", 50.0)), SHORT)
        return build(*a, **k)

    monkeypatch.setattr(agprob, "build_problem", cut_problem)
    import agclab.tuning as agtun
    import agclab.tuning.study as agstudy

    study = agstudy.run_study

    @functools.wraps(study)
    def cut_study(*a, **k):
        k["runs"] = min(int(k.get("runs", 30)), 2)
        if k.get("dask") is None:
            k["workers"] = 1    # in this process: a class defined in an example cannot go to a worker
        st = k.get("settings")
        if getattr(st, "max_evaluations", None) and st.max_evaluations > BUDGET:
            k["settings"] = dataclasses.replace(st, max_evaluations=BUDGET)
        return study(*a, **k)

    monkeypatch.setattr(agstudy, "run_study", cut_study)
    monkeypatch.setattr(agtun, "run_study", cut_study)


_PYTHON = r"(?:\S*/)?python3?"
#: ``[python] benchmarks/X.py ...`` or ``[python] tools/X.py ...``: (script, the rest)
_SCRIPT = re.compile(rf"^(?:{_PYTHON}\s+)?((?:benchmarks|tools)/[\w.-]+\.py)(?:\s+(.*))?$", re.S)
#: ``python -m agclab[.module] ...``: (module, the rest)
_MODULE = re.compile(rf"^{_PYTHON}\s+-m\s+(agclab(?:\.[\w.]+)?)(?:\s+(.*))?$", re.S)
#: installation and build steps, which CI runs itself (``make test``, ``make docs``)
_SETUP = re.compile(rf"^(?:make\b|(?:\S*/)?pip3?\s|{_PYTHON}\s+-m\s+(?:venv|pip)\b|(?:\S*/)?mkdocs\b)")


def classify(cmd: str) -> str | None:
    """What a shell line is: ``agclab`` (also ``python -m agclab ...``), ``module`` (``python -m
    agclab.X``), ``script`` (a benchmark or tool), ``setup`` (installation, build), or None."""
    m = _MODULE.match(cmd)
    if m:
        return "agclab" if m.group(1) == "agclab" else "module"
    if cmd == "agclab" or cmd.startswith("agclab "):
        return "agclab"
    if _SCRIPT.match(cmd):
        return "script"
    if _SETUP.match(cmd):
        return "setup"
    return None


def agclab_form(cmd: str) -> str:
    """``python -m agclab ARGS`` as ``agclab ARGS`` (the same entry point, agclab.__main__)."""
    m = _MODULE.match(cmd)
    return f"agclab {m.group(2) or ''}".strip() if m and m.group(1) == "agclab" else cmd


def _runnable(cmd: str) -> bool:
    """An ``agclab`` or ``python -m agclab...`` command run by test_examples_run (a benchmark's
    or tool's full run is too slow for the tests: test_documented_options_in_help runs their
    ``--help``)."""
    kind = classify(cmd)
    cmd = agclab_form(cmd)
    return (kind in ("agclab", "module") and "..." not in cmd
            and not any(cmd.startswith(k) for k in SKIP_COMMANDS))


def _examples():
    """The files with at least one example to run."""
    out = []
    for f in FILES:
        if any(not skip and (lang in ("python", "toml") or (lang == "sh" and any(map(_runnable, commands(code)))))
               for lang, code, skip, line in blocks(f)):
            out.append(pytest.param(f, id=f))
    return out


def _run_main(fn, argv, out, err) -> int:
    """``fn()`` with stdout and stderr captured (and ``sys.argv[1:] = argv`` unless None); its
    exit status (a SystemExit's code, 0 for None)."""
    saved = list(sys.argv)
    if argv is not None:
        sys.argv[1:] = argv
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = fn()
            except SystemExit as e:   # --help, or a __main__'s sys.exit
                code = e.code
    finally:
        sys.argv[:] = saved
    return 0 if code is None else code


@pytest.mark.parametrize("path", _examples())
def test_examples_run(path, tmp_path, monkeypatch, short_horizons):
    work = tmp_path / "work"
    work.mkdir()
    _stand_ins(work)
    monkeypatch.chdir(work)
    monkeypatch.syspath_prepend(str(ROOT / "examples"))
    (work / "examples").symlink_to(ROOT / "examples")          # "examples/my_pi.py:MyPI" as in the docs
    namespace: dict = {"__name__": "__doc_example__"}
    ran = skipped = 0
    for lang, code, skip, line in blocks(path):
        where = f"{path}:{line}"
        if skip or lang not in ("python", "toml", "sh"):
            skipped += skip is not None
            continue
        if lang == "python":
            exec(compile(code, where, "exec"), namespace)
            ran += 1
        elif lang == "toml":
            p = work / f"block{line}.toml"
            p.write_text(code)
            ag.load_system(p)
            ran += 1
        else:
            for cmd in commands(code):
                assert classify(cmd), (f"{where}: {cmd!r} is neither an agclab command, a benchmark or "
                                       "tool, nor an installation step: teach classify() or mark the block")
                if not _runnable(cmd):        # a benchmark or tool (--help: test_documented_options_in_help),
                    continue                  # an installation or build step, in SKIP_COMMANDS, or a
                                              # placeholder for the reader's values
                out, err = io.StringIO(), io.StringIO()
                if classify(cmd) == "module":     # python -m agclab.X: its __main__, in this process
                    argv = shlex.split(_MODULE.match(cmd).group(2) or "")
                    code_ = _run_main(lambda: runpy.run_module(_MODULE.match(cmd).group(1), run_name="__main__",
                                                               alter_sys=True), argv, out, err)
                else:
                    argv = shortened(shlex.split(agclab_form(cmd))[1:])
                    code_ = _run_main(lambda: main(argv), None, out, err)
                assert code_ == 0, f"{where}: {cmd}\n{err.getvalue()}"
                _best_stand_in(argv, work)
                ran += 1
    assert ran > 0


def test_skip_markers_have_reasons():
    """Every skipped block and command says why (the reason is the marker's text)."""
    for f in FILES:
        for lang, code, skip, line in blocks(f):
            if skip is not None:
                assert len(skip) > 10, f"{f}:{line}"
    assert all(len(v) > 20 for v in SKIP_COMMANDS.values())


def test_every_block_has_a_language():
    """Unlabelled fences would be left out silently: every block says what it is."""
    for f in FILES:
        text = (ROOT / f).read_text()
        opening = [m for m in re.finditer(r"^```(\w*)", text, re.M)][::2]
        bare = [text.count("\n", 0, m.start()) + 1 for m in opening if not m.group(1)]
        assert not bare, f"{f}: blocks without a language at lines {bare}"


# --- doc commands (issue 19, item 9): benchmarks, tools and python -m agclab.X -------------

_INLINE = re.compile(r"`([^`\n]+(?:\n[^`\n]+)?)`")


def _prose(text: str) -> str:
    """``text`` with its fenced blocks blanked (line numbers kept)."""
    return _FENCE.sub(lambda m: "\n" * m.group(0).count("\n"), text)


def doc_commands():
    """(where, command, kind) of every benchmark, tool and ``python -m agclab.X`` command in the
    docs: the lines of their shell blocks (marked ones too: a skip marker spares a command its
    full run, not its ``--help``) and their inline code spans that run one (a Python before the
    script or options after it; a bare ``benchmarks/x.py`` is a reference, test_scripts_exist)."""
    out = []
    for f in FILES:
        for lang, code, skip, line in blocks(f):
            if lang == "sh":
                out += [(f"{f}:{line}", c, classify(c)) for c in commands(code) if classify(c) in ("script", "module")]
        text = _prose((ROOT / f).read_text())
        for m in _INLINE.finditer(text):
            cmd = " ".join(m.group(1).split())
            kind = classify(cmd)
            if kind == "module" or (kind == "script" and (" " in cmd)):
                out.append((f"{f}:{text.count(chr(10), 0, m.start()) + 1}", cmd, kind))
    return out


def _target(cmd: str) -> str:
    """The script (``benchmarks/x.py``) or module (``agclab.x``) a doc command runs."""
    m = _MODULE.match(cmd) or _SCRIPT.match(cmd)
    return m.group(1)


def documented_options(cmd: str) -> list[str]:
    """The ``--options`` written in a doc command (``--a=b`` as ``--a``; a quoted value such as
    ``--args "--ipfc --storage bess"`` is the option's value, not options of the script)."""
    m = _MODULE.match(cmd) or _SCRIPT.match(cmd)
    try:
        words = shlex.split(m.group(2) or "")
    except ValueError:                 # an unbalanced quote in a placeholder
        words = (m.group(2) or "").split()
    return [w.split("=")[0] for w in words if re.fullmatch(r"--[A-Za-z][\w-]*(=\S*)?", w)]


def _targets():
    by = {}
    for where, cmd, kind in doc_commands():
        by.setdefault(_target(cmd), []).append((where, cmd))
    return [pytest.param(t, by[t], id=t) for t in sorted(by)]


def _help(target: str) -> tuple[int, str]:
    """``target --help`` in this process (exit status, stdout + stderr).  A benchmark's full run
    takes minutes, so the tests run only its ``--help``; a script that has no argument parser
    would run in full, and is refused before it starts."""
    out, err = io.StringIO(), io.StringIO()
    saved_env = dict(__import__("os").environ)
    try:
        if target.startswith("agclab"):
            code = _run_main(lambda: runpy.run_module(target, run_name="__main__", alter_sys=True),
                             ["--help"], out, err)
        else:
            path = ROOT / target
            assert "ArgumentParser" in path.read_text(), f"{target} has no argument parser, so no --help"
            saved = list(sys.argv)
            sys.argv[0] = str(path)
            try:
                code = _run_main(lambda: runpy.run_path(str(path), run_name="__main__"), ["--help"], out, err)
            finally:
                sys.argv[:] = saved
    finally:
        import os
        os.environ.clear()
        os.environ.update(saved_env)
    return code, out.getvalue() + err.getvalue()


def _options(help_text: str) -> set[str]:
    """The options a ``--help`` defines: those of its usage and the heads of its option list
    (an option named only in another option's help text is not one)."""
    usage = help_text[help_text.find("usage:"):].split("\n\n", 1)[0]
    heads = [ln.strip().split("  ")[0] for ln in help_text.splitlines() if re.match(r"\s{2,6}-", ln)]
    return set(re.findall(r"(?<![\w-])--[A-Za-z][\w-]*", usage + "\n" + "\n".join(heads)))


def _mentions(help_text: str, option: str) -> bool:
    return option in _options(help_text)


@pytest.mark.parametrize("target, uses", _targets())
def test_documented_options_in_help(target, uses):
    """Each benchmark, tool and ``python -m agclab.X`` the docs run: its ``--help`` exits 0, its
    usage names it, and it lists every option a doc command gives it (docs drifting from the
    scripts fail here).  Only ``--help``: a benchmark's full run is too slow for the tests
    (``python -m agclab.X`` commands also run in full in test_examples_run unless marked)."""
    code, text = _help(target)
    assert code == 0, f"{target} --help: exit {code}\n{text}"
    usage = text[text.find("usage:"):].split("\n", 1)[0] if "usage:" in text else ""
    name = Path(target).name if target.endswith(".py") else target
    assert name in usage, f"{target} --help: the usage does not name it: {usage!r}"
    missing = [(where, opt) for where, cmd in uses for opt in documented_options(cmd) if not _mentions(text, opt)]
    assert not missing, f"options the docs give {target} that its --help does not list: {missing}"


def test_scripts_exist():
    """Every ``benchmarks/x.py`` and ``tools/x.py`` the docs name (commands and references) exists."""
    missing = []
    for f in FILES:
        text = (ROOT / f).read_text()
        for m in re.finditer(r"(?<![\w/.-])((?:benchmarks|tools)/[\w.-]+\.py)\b", text):
            if not (ROOT / m.group(1)).is_file():
                missing.append(f"{f}:{text.count(chr(10), 0, m.start()) + 1}: {m.group(1)}")
    assert not missing, missing


def test_doc_commands_found():
    """The collection above finds the doc commands it is meant to (a regex that stopped
    matching would leave every check here vacuous)."""
    targets = {_target(c) for _, c, _ in doc_commands()}
    assert {"agclab.facts_study", "tools/mutation.py", "benchmarks/bench_storage.py",
            "benchmarks/bench_kernel_ab.py"} <= targets, targets
    assert classify("python -m agclab studies") == "agclab" and _runnable("python -m agclab studies")
    assert classify(".venv/bin/python benchmarks/bench_storage.py --rounds 21") == "script"
    assert classify("rm -rf results") is None
    assert documented_options('benchmarks/bench_compile.py --args "--ipfc --storage bess" --kinds=fpid') == \
        ["--args", "--kinds"]


# --- documented outputs -------------------------------------------------------------------

_OUTPUT = re.compile(r"<!--\s*doc-test:\s*output:\s*(.*?)\s*-->\s*$")


def _agclab(cmd: str) -> tuple[int, str]:
    """An ``agclab`` command in this process: (exit status, stdout)."""
    out, err = io.StringIO(), io.StringIO()
    code = _run_main(lambda: main(shlex.split(agclab_form(cmd))[1:]), None, out, err)
    return code, out.getvalue()


def documented_outputs():
    """(where, command, the lines shown) of each ``text`` block marked
    ``<!-- doc-test: output: agclab ... -->``: what the docs say the command prints."""
    out = []
    for f in FILES:
        text = (ROOT / f).read_text()
        for m in _FENCE.finditer(text):
            before = text[:m.start()].rstrip("\n").splitlines()[-1:]
            o = _OUTPUT.search(before[0]) if before else None
            if o:
                out.append((f"{f}:{text.count(chr(10), 0, m.start()) + 1}", o.group(1),
                            [ln.rstrip() for ln in m.group(2).splitlines()]))
    return out


def test_documented_outputs():
    """A marked output block is the command's real output, line by line: the block's lines are
    a run of consecutive lines of what the command prints (a doc may show part of it)."""
    shown = documented_outputs()
    assert any(cmd == "agclab studies" for _, cmd, _ in shown), "no documented output of agclab studies"
    for where, cmd, lines in shown:
        assert classify(cmd) == "agclab", f"{where}: {cmd}"
        code, out = _agclab(cmd)
        real = [ln.rstrip() for ln in out.splitlines()]
        assert code == 0 and lines, f"{where}: {cmd}"
        start = real.index(lines[0]) if lines[0] in real else None
        assert start is not None, f"{where}: {cmd} prints no line {lines[0]!r}; it prints:\n{out}"
        for k, ln in enumerate(lines):
            got = real[start + k] if start + k < len(real) else "<end of output>"
            assert ln == got, f"{where}, line {k + 1} of the block: {cmd} prints\n  {got!r}\nthe doc shows\n  {ln!r}"


def test_builtin_studies_table():
    """docs/catalogue.md's table of built-in studies names each study ``agclab studies`` lists, in its order."""
    code, out = _agclab("agclab studies --json")
    names = [s["name"] for s in json.loads(out)["studies"]]
    text = (ROOT / "docs" / "catalogue.md").read_text()
    section = text.split("\n## Built-in studies\n", 1)[1].split("\n#", 1)[0]
    table = re.findall(r"^\| `([\w-]+)` \|", section, re.M)
    assert table == names, f"docs/catalogue.md lists {table}; agclab studies: {names}"


def _subcommands() -> list[str]:
    """The commands ``agclab --help`` lists."""
    code, out = _agclab("agclab --help")
    assert code == 0
    body = out.split("positional arguments:", 1)[1].split("\noptions:", 1)[0]
    return re.findall(r"^    (\w[\w-]*)", body, re.M)


def test_cli_reference_lists_every_command():
    """README.md's "Command line" block (the CLI reference: one example or more per command)
    uses every command ``agclab --help`` lists, and no other."""
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Command line\n", 1)[1]
    block = _FENCE.search(section).group(2)
    used = {shlex.split(agclab_form(c))[1] for c in commands(block)
            if classify(c) == "agclab" and not shlex.split(agclab_form(c))[1].startswith("-")}
    listed = _subcommands()
    assert len(listed) >= 10 and sorted(used) == sorted(listed), \
        f"README.md's Command line uses {sorted(used)}; agclab --help lists {sorted(listed)}"


def _synopses():
    """(where, command, options) of each ``text`` block that is a synopsis (starts ``agclab COMMAND``)."""
    out = []
    for f in FILES:
        for lang, code, skip, line in blocks(f):
            m = re.match(r"agclab ([\w-]+)\s", code)
            if lang == "text" and m:
                out.append((f"{f}:{line}", m.group(1), re.findall(r"(?<![\w-])--[A-Za-z][\w-]*", code)))
    return out


def test_synopses_match_help():
    """Each synopsis in the docs (``agclab reproduce [--quick] ...``) names a command ``agclab
    --help`` lists, and gives only options that command's ``--help`` lists."""
    found = _synopses()
    assert {"reproduce", "catalogue-study", "tune", "benchmark-optimizers"} <= {c for _, c, _ in found}
    listed = _subcommands()
    for where, command, options in found:
        assert command in listed, f"{where}: agclab {command}"
        code, help_text = _agclab(f"agclab {command} --help")
        missing = [o for o in options if not _mentions(help_text, o)]
        assert not missing, f"{where}: agclab {command} --help does not list {missing}"


def test_the_pages_generated_from_the_code_render():
    """docs/hooks/generated.py renders ``cli.md`` and ``toml.md``'s key tables from the code
    when mkdocs builds the site (``make docs``); a name it reads that the code lost (the
    ``config._FACTS`` of 2026-12-24) failed only the docs build, after the whole suite had
    passed.  Here both renderings run, in a fresh interpreter (the hook puts this tree's
    ``src`` first on the path and would drop an agclab imported from elsewhere), with
    mkdocs's ``File`` stubbed (the hook needs it only to add the page): every table of the
    TOML page and every subcommand of the CLI page must be there."""
    import subprocess

    code = (
        "import importlib.util, sys, types\n"
        "for name in ('mkdocs', 'mkdocs.structure', 'mkdocs.structure.files'):\n"
        "    sys.modules.setdefault(name, types.ModuleType(name))\n"
        "sys.modules['mkdocs.structure.files'].File = getattr(sys.modules['mkdocs.structure.files'], 'File', object)\n"
        f"spec = importlib.util.spec_from_file_location('generated_hook', {str(ROOT / 'docs/hooks/generated.py')!r})\n"
        "hook = importlib.util.module_from_spec(spec); spec.loader.exec_module(hook)\n"
        "toml, cli = hook.toml_keys(), hook.cli_reference()\n"
        "print(toml); print('=====CLI====='); print(cli)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    toml, cli = out.stdout.split("=====CLI=====")
    for table in ("top level", "`[[areas]]`", "`[[areas.units]]`", "`[[lines]]`", "`[[facts]]`"):
        assert f"| {table} | " in toml, table
    assert "| `[[facts]]` | `kind`, `line`, `name`, `src`, and the parameters its kind declares" in toml
    for unit in ("reheat", "nonreheat", "hydro", "gas"):      # by name (the page showed class reprs)
        assert f"| `{unit}` | " in toml, unit
    assert "<class" not in toml
    from agclab.cli import build_parser

    commands = next(a for a in build_parser()._actions if a.__class__.__name__ == "_SubParsersAction").choices
    for name in commands:
        assert f"agclab {name}" in cli, name
