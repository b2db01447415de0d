"""Run test files on chosen mutants of a finished ``tools/mutation.py`` run, one forked
pytest per mutant (how docs/testing.md's "killed by tests added after the run" were tried).

Usage (from the repository root)::

    python tools/mutation_check.py build/mutation/pareto NAMES.txt tests/test_pareto_archive.py

``NAMES.txt`` holds one mutmut mutant name a line (``agclab.tuning.pareto.x_dominates__mutmut_2``;
the names are in the run's ``survivors.txt``).  Each mutant is selected with mutmut's
``MUTANT_UNDER_TEST`` and the run's ``mutants/src`` first on the import path; the tests are
the work tree's (pass absolute paths or paths relative to the repository root).  Prints
``NAME: killed`` (the tests failed), ``NAME: survived`` or ``NAME: rc=N``.  ``--warm``
runs the tests once on the original code before the forks, as mutmut does, so that every
fork inherits the imported modules and the kernels those tests loaded (a fork otherwise
loads them again: seconds per mutant for a CLI test).  ``--timeout S`` stops a mutant's
tests after S seconds of wall time and prints ``NAME: timeout`` (a mutant that lets a
refused option through and so starts a whole study).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] + " " + __doc__.splitlines()[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="the folder of a finished run (build/mutation/<target>)")
    ap.add_argument("names", help="a file of mutant names, one a line (from the run's survivors.txt)")
    ap.add_argument("tests", nargs="+", help="test files or node ids to run on each mutant")
    ap.add_argument("--warm", action="store_true", help="run the tests once on the original code first")
    ap.add_argument("--timeout", type=float, default=None, metavar="S",
                    help="stop a mutant's tests after S seconds of wall time (printed as timeout)")
    a = ap.parse_args(argv)
    run, names_file, tests = a.run, a.names, a.tests
    tests = [str(Path(t.split("::")[0]).resolve()) + ("::" + t.split("::", 1)[1] if "::" in t else "")
             for t in tests]
    rootdir = str(Path(tests[0].split("::")[0]).parent.parent)
    names = [line.strip() for line in Path(names_file).read_text().splitlines() if line.strip()]
    sys.path.insert(0, str(Path(run).resolve() / "mutants" / "src"))
    os.chdir(run)
    import pytest

    import agclab.tuning  # noqa: F401  (imported once, before the forks)

    if a.warm:
        os.environ["MUTANT_UNDER_TEST"] = ""          # every trampoline calls the original
        rc = int(pytest.main(["-q", "-p", "no:cacheprovider", "--rootdir", rootdir, *tests]))
        print(f"warm-up on the original code: rc={rc}", flush=True)

    for n in names:
        pid = os.fork()
        if pid == 0:
            os.environ["MUTANT_UNDER_TEST"] = n
            if a.timeout:
                signal.setitimer(signal.ITIMER_REAL, a.timeout)   # SIGALRM ends the child
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            os.dup2(devnull, 2)
            os._exit(int(pytest.main(["-x", "-q", "-p", "no:cacheprovider", "--rootdir", rootdir, *tests])))
        _, status = os.waitpid(pid, 0)
        rc = os.waitstatus_to_exitcode(status)
        verdict = ("survived" if rc == 0 else "killed" if rc == 1
                   else "timeout" if rc == -signal.SIGALRM else f"rc={rc}")
        print(f"{n}: {verdict}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
