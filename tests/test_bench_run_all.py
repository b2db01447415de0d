"""``make bench`` (benchmarks/run_all.py) appends what the benchmarks printed to
docs/benchmarks.md as a dated section, newest first, without losing what was there.

What is compared: the file after a run of two stand-in benchmarks (tiny scripts in a
temporary folder, so that no real benchmark runs here) against the file before: the
introduction and every older section kept byte for byte, the new section between them with
the date, the machine line, each command and its output as printed, and a failing
benchmark's exit status both in the section and in run_all's own status.  Exact string
checks: nothing here is numerical.
"""

from __future__ import annotations

import importlib.util
import sys
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run_all():
    spec = importlib.util.spec_from_file_location("run_all", ROOT / "benchmarks" / "run_all.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_make_bench_appends_a_dated_section_after_the_introduction(tmp_path, monkeypatch):
    ra = _run_all()
    (tmp_path / "bench_a.py").write_text("print('a: ratio 1.00 (after / before)')\n")
    (tmp_path / "bench_b.py").write_text("import sys\nprint('b: ' + ' '.join(sys.argv[1:]))\nsys.exit(3)\n")
    monkeypatch.setattr(ra, "HERE", tmp_path)
    monkeypatch.setattr(ra, "BENCHES", ["bench_a.py", "bench_b.py"])
    monkeypatch.setattr(ra, "NO_QUICK", {"bench_a.py"})
    intro = "# Benchmarks and measurement history\n\nIntro text.\n"
    older = "## 2026-01-01: an older measurement\n\nold figures\n"
    out = tmp_path / "benchmarks.md"
    out.write_text(intro + "\n" + older)
    rc = ra.main(["--quick", "--out", str(out)])
    assert rc == 3  # a failing benchmark fails make bench
    text = out.read_text()
    assert text.startswith(intro)
    assert text.endswith(older)
    new = text[len(intro):-len(older)]
    today = datetime.now(timezone.utc).strftime("%Y-%m-%d")
    assert new.lstrip().startswith(f"## {today}: make bench --quick")
    assert "`python benchmarks/bench_a.py`:" in new  # bench_a takes no --quick
    assert "a: ratio 1.00 (after / before)" in new
    assert "`python benchmarks/bench_b.py --quick` (exit status 3):" in new
    assert "b: --quick" in new
    assert "cores, Python " + sys.version.split()[0] in new


def test_no_write_leaves_the_file_alone(tmp_path, monkeypatch):
    ra = _run_all()
    (tmp_path / "bench_a.py").write_text("print('a')\n")
    monkeypatch.setattr(ra, "HERE", tmp_path)
    monkeypatch.setattr(ra, "BENCHES", ["bench_a.py"])
    out = tmp_path / "benchmarks.md"
    out.write_text("# B\n")
    assert ra.main(["--no-write", "--out", str(out)]) == 0
    assert out.read_text() == "# B\n"
