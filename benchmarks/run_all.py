"""Run every benchmark in this folder, one after another (``make bench``), and append what
they printed to ``docs/benchmarks.md`` as a dated section.

Each benchmark prints its own figures with the baselines it measures in the same run (the
ratios are what to compare between machines and days; absolute times on a shared machine
move by tens of percent).  The section written says when, on which machine (CPU model,
cores, load average before and after), at which commit, with which command, and holds each
benchmark's output as printed.  ``--quick`` passes smaller budgets to the benchmarks;
``--no-write`` only prints.

Usage::

    python benchmarks/run_all.py [--quick] [--no-write] [--out docs/benchmarks.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BENCHES = ["bench_simulator.py", "bench_tuning.py", "bench_robustness.py", "bench_optimizers.py",
           "bench_catalogue.py"]
#: the benchmarks that take no --quick
NO_QUICK = {"bench_robustness.py"}


def machine() -> str:
    """CPU model, cores and Python of this machine, as one line."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.system()}"


def load_average() -> str:
    try:
        return "{:.1f} / {:.1f} / {:.1f}".format(*os.getloadavg())
    except OSError:  # pragma: no cover - not on every platform
        return "unknown"


def commit() -> str:
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True, check=True).stdout.strip()
        return rev + (" (with uncommitted changes)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def section(outputs: list[tuple[str, int, str]], quick: bool, before: str, after: str, started: datetime) -> str:
    """The Markdown section of one ``make bench`` run."""
    head = [f"## {started:%Y-%m-%d}: make bench{' --quick' if quick else ''}", "",
            f"`python benchmarks/run_all.py{' --quick' if quick else ''}` at {started:%H:%M} UTC, commit {commit()}; "
            f"{machine()}; load average (1/5/15 min) {before} before, {after} after.  Each benchmark's output as "
            "printed (its ratios are against baselines measured in the same run):", ""]
    for cmd, rc, out in outputs:
        head += [f"`{cmd}`" + ("" if rc == 0 else f" (exit status {rc})") + ":", "", "```text", out.rstrip(), "```", ""]
    return "\n".join(head)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smaller budgets (passed to each benchmark that has them)")
    ap.add_argument("--no-write", action="store_true", help="print only; do not append to docs/benchmarks.md")
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks.md"), help="the file to append the section to")
    a = ap.parse_args(argv)
    started = datetime.now(timezone.utc)
    before = load_average()
    rc = 0
    outputs = []
    for name in BENCHES:
        args = ["--quick"] if a.quick and name not in NO_QUICK else []
        cmd = " ".join(["python", f"benchmarks/{name}", *args])
        print(f"\n=== {cmd}", flush=True)
        p = subprocess.run([sys.executable, str(HERE / name), *args], stdout=subprocess.PIPE, text=True)
        sys.stdout.write(p.stdout)
        sys.stdout.flush()
        outputs.append((cmd, p.returncode, p.stdout))
        rc |= p.returncode
    if not a.no_write:
        text = section(outputs, a.quick, before, load_average(), started)
        out = Path(a.out)
        old = out.read_text(encoding="utf-8") if out.exists() else "# Benchmarks and measurement history\n"
        # newest first: the section goes after the file's introduction (before its first dated section)
        i = old.find("\n## ")
        new = (old.rstrip() + "\n\n" + text) if i < 0 else (old[:i + 1] + text + "\n" + old[i + 1:])
        out.write_text(new, encoding="utf-8")
        print(f"\nappended to {out}", flush=True)
    return rc


if __name__ == "__main__":
    sys.exit(main())
