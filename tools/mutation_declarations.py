"""Mutation testing of class-level declarations, which mutmut does not mutate.

mutmut 3 mutates only the bodies of functions and methods (it swaps them through
trampolines at run time), so a component's parameter declarations -- ``Tg = Param(0.08,
"s", ..., ParamKind.PLANT, low=0.0, low_open=True)`` -- and the defaults of the model's
dataclasses (``Kp: float = 120.0``) are never changed by it, although they are what a
user gets by default and what the validation checks.  This module mutates them the
way mutmut mutates code (same operators, one edit per mutant), writes each mutant into
the scratch copy and runs the target's tests on it in a forked child of a process that
has imported the heavy libraries (numpy, scipy, numba, pytest, ...) but not agclab, so
each mutant costs an agclab import and the tests, not an interpreter start.

Mutated: in the component files, every assignment in a class body (parameters,
options, states, ``kind_name``, ``rate_limited``, ``has_governor``, ...) and every
module-level assignment other than ``__all__`` (``_POS = {"low": 0.0, ...}``); in
``model.py``, the field defaults of its dataclasses.  Not mutated: documentation text
(a parameter's ``unit`` and ``info``, a state's or option's ``info``), enum classes
(as mutmut), docstrings, ``repr=`` flags of dataclass fields.

Operators: a number n -> n + 1; True <-> False; ``ParamKind``/``Section``/
``DerivativeMode`` members -> each other member; a string s -> "XX" + s + "XX"; each
keyword argument (or ``**mapping``) of a call removed.

Used by tools/mutation.py (target ``declarations``); results in the same form as
mutmut's (killed, survived, timeout), with the mutant's diff for every survivor.
"""

from __future__ import annotations

import difflib
import glob
import json
import os
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import libcst as cst

#: positional indices / keywords of documentation strings, per constructor
_DOC_POS = {"Param": (1, 2), "State": (1, 2), "Option": (1,)}
_DOC_KW = {"unit", "info", "repr"}
#: fields of the declaration classes themselves (base.py) that are documentation or set by
#: ``Component.__init_subclass__`` (the attribute name)
_DOC_FIELDS = {"Param.unit", "Param.info", "Param.name", "Option.info", "Option.name", "State.info",
               "State.unit"}
#: enum members a declaration may name, and their alternatives
_ENUMS = {"ParamKind": ("PLANT", "TUNABLE", "OPTION"), "Section": ("MAIN", "SHAPE"),
          "DerivativeMode": ("EXACT", "FILTERED")}
_ENUM_BASES = {"Enum", "IntEnum", "StrEnum", "Flag", "IntFlag"}


@dataclass
class Mutant:
    name: str          # agclab.components.units.reheat.Reheat.Tg__decl_3
    path: str          # relative to the scratch copy
    source: str        # the whole mutated file
    diff: str


def _call_name(call: cst.Call) -> str | None:
    f = call.func
    if isinstance(f, cst.Name):
        return f.value
    if isinstance(f, cst.Attribute):
        return f.attr.value
    return None


class _Collect(cst.CSTVisitor):
    """Candidate nodes inside one declaration's value (documentation strings left out)."""

    def __init__(self):
        self.nodes: list[tuple[cst.CSTNode, cst.CSTNode, str]] = []   # (old, new, what)
        self._skip: set[int] = set()

    def visit_Call(self, node: cst.Call):
        name = _call_name(node)
        pos = [a for a in node.args if a.keyword is None and not a.star]
        for i in _DOC_POS.get(name, ()):
            if i < len(pos):
                self._skip.add(id(pos[i].value))
        for a in node.args:
            if a.keyword is not None and a.keyword.value in _DOC_KW:
                self._skip.add(id(a.value))
                continue
            if a.keyword is not None or a.star == "**":
                label = a.keyword.value if a.keyword is not None else f"**{cst.Module([]).code_for_node(a.value)}"
                rest = [b for b in node.args if b is not a]
                if rest:
                    rest[-1] = rest[-1].with_changes(comma=cst.MaybeSentinel.DEFAULT)
                self.nodes.append((node, node.with_changes(args=rest), f"drop {label}"))

    def on_visit(self, node):
        if id(node) in self._skip:
            return False
        return super().on_visit(node)

    def visit_Integer(self, node: cst.Integer):
        self.nodes.append((node, cst.Integer(str(int(node.value, 0) + 1)), "number + 1"))

    def visit_Float(self, node: cst.Float):
        self.nodes.append((node, cst.Float(repr(float(node.value) + 1.0)), "number + 1"))

    def visit_Name(self, node: cst.Name):
        if node.value in ("True", "False"):
            self.nodes.append((node, cst.Name("False" if node.value == "True" else "True"), "flip"))

    def visit_Attribute(self, node: cst.Attribute):
        if isinstance(node.value, cst.Name) and node.value.value in _ENUMS:
            for m in _ENUMS[node.value.value]:
                if m != node.attr.value:
                    self.nodes.append((node, node.with_changes(attr=cst.Name(m)), f"-> {m}"))
        return False

    def visit_SimpleString(self, node: cst.SimpleString):
        q = node.quote
        body = node.value[len(node.prefix) + len(q):-len(q)]
        self.nodes.append((node, node.with_changes(value=f"{node.prefix}{q}XX{body}XX{q}"), "string"))

    def visit_ConcatenatedString(self, node):
        return False


def _is_enum(cls: cst.ClassDef) -> bool:
    for b in cls.bases:
        v = b.value
        n = v.attr.value if isinstance(v, cst.Attribute) else getattr(v, "value", None)
        if n in _ENUM_BASES:
            return True
    return False


def _is_dataclass(cls: cst.ClassDef) -> bool:
    for d in cls.decorators:
        e = d.decorator
        e = e.func if isinstance(e, cst.Call) else e
        if getattr(e, "value", None) == "dataclass" or getattr(getattr(e, "attr", None), "value", None) == "dataclass":
            return True
    return False


def _declarations(module: cst.Module, dataclass_defaults_only: bool):
    """(owner label, statement) of every declaration to mutate."""
    out = []
    for stmt in module.body:
        if isinstance(stmt, cst.ClassDef) and isinstance(stmt.body, cst.IndentedBlock):
            if _is_enum(stmt) or (dataclass_defaults_only and not _is_dataclass(stmt)):
                continue
            for s in stmt.body.body:
                if not isinstance(s, cst.SimpleStatementLine):
                    continue
                for small in s.body:
                    if dataclass_defaults_only and not (isinstance(small, cst.AnnAssign) and small.value is not None):
                        continue
                    if isinstance(small, (cst.Assign, cst.AnnAssign)) and small.value is not None:
                        tgt = small.target if isinstance(small, cst.AnnAssign) else small.targets[0].target
                        name = getattr(tgt, "value", "?")
                        if name == "__slots__" or f"{stmt.name.value}.{name}" in _DOC_FIELDS:
                            continue
                        out.append((f"{stmt.name.value}.{name}", small))
        elif isinstance(stmt, cst.SimpleStatementLine) and not dataclass_defaults_only:
            for small in stmt.body:
                if isinstance(small, cst.Assign):
                    name = getattr(small.targets[0].target, "value", "?")
                    if name not in ("__all__",):
                        out.append((name, small))
    return out


def mutants_of(path: str, source: str, module_name: str) -> list[Mutant]:
    module = cst.parse_module(source)
    defaults_only = path.endswith("model.py")
    out = []
    for owner, stmt in _declarations(module, defaults_only):
        col = _Collect()
        stmt.value.visit(col)
        for k, (old, new, what) in enumerate(col.nodes, 1):
            new_stmt = stmt.deep_replace(old, new) if old is not stmt.value else stmt.with_changes(value=new)
            mutated = module.deep_replace(stmt, new_stmt).code
            if mutated == source:
                continue
            diff = "".join(difflib.unified_diff(source.splitlines(True), mutated.splitlines(True),
                                                f"a/{path}", f"b/{path}", n=0))
            out.append(Mutant(f"{module_name}.{owner}__decl_{k}", path, mutated, f"# {what}\n{diff}"))
    return out


def collect(work: Path, patterns: list[str]) -> list[Mutant]:
    out = []
    for pat in patterns:
        for f in sorted(glob.glob(str(work / pat))):
            rel = os.path.relpath(f, work)
            if rel.endswith("__init__.py"):
                continue
            mod = rel[len("src/"):-3].replace(os.sep, ".")
            out += mutants_of(rel, Path(f).read_text(), mod)
    return out


# ----------------------------------------------------------------------------- running
def _preload():
    """Import what the tests need from outside agclab once, before forking."""
    for m in ("numpy", "scipy", "scipy.integrate", "scipy.linalg", "scipy.signal", "numba", "control",
              "pytest", "hypothesis", "skfuzzy", "tomllib"):
        try:
            __import__(m)
        except ImportError:
            pass


def _run_child(work: Path, tests: list[str], log_fd: int) -> int:
    os.dup2(log_fd, 1)
    os.dup2(log_fd, 2)
    import pytest

    return int(pytest.main(["--rootdir=.", "-x", "-q", "-p", "no:cacheprovider", "--hypothesis-seed=0",
                            "--tb=line", *tests]))


def _fork_run(work: Path, tests: list[str], log, timeout: float) -> tuple[int | None, float]:
    log.flush()
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:  # child
        code = 3
        try:
            code = _run_child(work, tests, log.fileno())
        except BaseException:  # an import error of the mutant, anything: a failed check
            code = 2
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    while True:
        done, st = os.waitpid(pid, os.WNOHANG)
        if done:
            return (os.waitstatus_to_exitcode(st), time.monotonic() - t0)
        if time.monotonic() - t0 > timeout:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return (None, time.monotonic() - t0)
        time.sleep(0.05)


def run(work: Path, patterns: list[str], tests: list[str], progress=print) -> dict:
    """Run every declaration mutant; returns {"status": name -> status, "diffs": name -> diff}."""
    work = Path(work).resolve()
    sys.dont_write_bytecode = True          # a mutated file is always compiled afresh
    os.environ["PYTHONDONTWRITEBYTECODE"] = "1"
    for d in work.joinpath("src").rglob("__pycache__"):
        for f in d.glob("*.pyc"):
            f.unlink()
    os.chdir(work)
    sys.path[:0] = [str(work / "src"), str(work)]
    _preload()
    mutants = collect(work, patterns)
    progress(f"   {len(mutants)} declaration mutants")
    status: dict[str, str] = {}
    diffs: dict[str, str] = {}
    with open(work / "declarations.log", "w") as log:
        log.write("== clean run\n")
        code, clean = _fork_run(work, tests, log, timeout=3600)
        if code != 0:
            raise RuntimeError(f"the tests fail on the unmutated code (exit {code}); see {work / 'declarations.log'}")
        timeout = 10.0 * clean + 30.0
        progress(f"   clean run {clean:.1f} s; timeout per mutant {timeout:.0f} s")
        t_start = time.monotonic()
        for i, m in enumerate(mutants, 1):
            target = work / m.path
            orig = target.read_text()
            target.write_text(m.source)
            try:
                log.write(f"== {m.name}\n")
                code, dt = _fork_run(work, tests, log, timeout)
            finally:
                target.write_text(orig)
            st = ("timeout" if code is None else "survived" if code == 0 else "killed")
            status[m.name] = st
            diffs[m.name] = m.diff
            log.write(f"-> {st} (exit {code}, {dt:.1f} s)\n")
            if i % 25 == 0 or i == len(mutants):
                el = time.monotonic() - t_start
                progress(f"   {i}/{len(mutants)} mutants, {sum(s == 'survived' for s in status.values())} "
                         f"survived, {el / 60:.1f} min")
    (work / "declarations.json").write_text(json.dumps({"status": status, "diffs": diffs}, indent=1))
    return {"status": status, "diffs": diffs}


def main(argv=None) -> int:
    """``python tools/mutation_declarations.py WORK PATTERN...``: run in a prepared scratch
    copy (tools/mutation.py prepares it and reads the results)."""
    import tomllib

    argv = sys.argv[1:] if argv is None else argv
    work = Path(argv[0]).resolve()
    tests = tomllib.loads((work / "pyproject.toml").read_text())["tool"]["mutmut"][
        "pytest_add_cli_args_test_selection"]
    run(work, argv[1:], tests, progress=lambda m: print(m, flush=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
