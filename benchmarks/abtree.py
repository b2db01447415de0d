"""What the A/B benchmarks (``bench_kernel_ab.py``, ``bench_driver_ab.py``) share: the
``--before`` tree they time this one against, and the load average they print."""

from __future__ import annotations

from pathlib import Path


def add_before(ap) -> None:
    """``--before TREE``: a checkout of the older tree (``git worktree add --detach``)."""
    ap.add_argument("--before", required=True, type=Path, help="a checkout of the older tree (has src/agclab)")


def check_before(ap, args) -> None:
    """Refuse (argparse's exit 2) a ``--before`` that holds no ``src/agclab``."""
    if not (args.before / "src" / "agclab").is_dir():
        ap.error(f"--before {args.before}: no src/agclab there")


def load_average() -> str:
    """The 1-minute load average, as printed in a benchmark's first line ("?" if unknown)."""
    try:
        return open("/proc/loadavg").read().split()[0]
    except OSError:
        return "?"
