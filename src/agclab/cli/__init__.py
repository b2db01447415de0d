"""The ``agclab`` command line: every subcommand, in one package.

``agclab.cli.common`` parses strings into library objects (the only place strings
live); each other module is one subcommand (``simulate``, ``tune`` and ``compare``,
``benchmark-optimizers``, ``reproduce``, ``catalogue-study``, ``standards-study``, ``robustness``, ``linear``, ``network``,
``studies``) with
its ``add_*_parser`` and ``cmd_*``.
Every user error (a bad option, a wrong number of parameters, a malformed file) is an
:class:`~agclab.errors.AgclabError`, printed as one line on stderr with exit status 2
and no traceback (the errors of one TOML file together: a line saying how many, then one
indented line each).
"""

from __future__ import annotations

import contextlib
import sys
import warnings
from typing import Sequence

from .. import _procs
from ..errors import AgclabError, AgclabWarning
from .common import one_line
from .common import (CONTROLLER_CHOICES, LOAD_CHOICES, OBJECTIVE_CHOICES, TUNABLE_CONTROLLER_CHOICES,
                     Parser, add_source_args, load_from_args, params_from_args, parse_band,
                     system_from_args)
from .simulate import simulate_command

__all__ = ["main", "build_parser", "system_from_args", "load_from_args", "params_from_args",
           "parse_band", "add_source_args", "CONTROLLER_CHOICES", "TUNABLE_CONTROLLER_CHOICES",
           "LOAD_CHOICES", "OBJECTIVE_CHOICES", "simulate_command"]


def build_parser() -> Parser:
    """The ``agclab`` parser with every subcommand."""
    from .. import __version__
    from .linear import add_linear_parser, cmd_linear
    from .network import add_network_parser, cmd_network
    from .reproduce import add_reproduce_parser, cmd_reproduce
    from .robustness import add_robustness_parser, cmd_robustness
    from .simulate import add_simulate_parser
    from .benchmark import add_benchmark_parser, cmd_benchmark
    from .catalogue import add_catalogue_parser, cmd_catalogue
    from .standards_study import add_standards_study_parser, cmd_standards_study
    from .studies import add_studies_parser, cmd_studies
    from .tune import add_compare_parser, add_tune_parser, cmd_compare, cmd_tune

    parser = Parser(
        prog="agclab",
        description="agclab: automatic generation control of interconnected power systems - "
                    "simulate, tune (DE, PSO, nevergrad, pymoo, cma), compare optimisers fairly, reproduce the "
                    "reference study, analyse robustness.")
    parser.add_argument("--version", action="version", version=f"agclab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    add_simulate_parser(sub)
    add_tune_parser(sub).set_defaults(func=cmd_tune)
    add_compare_parser(sub).set_defaults(func=cmd_compare)
    add_benchmark_parser(sub).set_defaults(func=cmd_benchmark)
    add_reproduce_parser(sub).set_defaults(func=cmd_reproduce)
    add_catalogue_parser(sub).set_defaults(func=cmd_catalogue)
    add_standards_study_parser(sub).set_defaults(func=cmd_standards_study)
    add_robustness_parser(sub).set_defaults(func=cmd_robustness)
    add_linear_parser(sub).set_defaults(func=cmd_linear)
    add_network_parser(sub).set_defaults(func=cmd_network)
    add_studies_parser(sub).set_defaults(func=cmd_studies)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``agclab ARGS``; return the exit status (0; 2 a user error; 130 Ctrl-C; 143 SIGTERM).

    A user error (:class:`~agclab.errors.AgclabError`: a bad option or file, a request
    the machine cannot hold, an output folder that cannot be written) and a failed
    allocation are printed as one line on stderr with status 2 (several errors of one TOML
    file: a line saying how many, then one indented line each); agclab's warnings
    (:class:`~agclab.errors.AgclabWarning`, such as a damaged record moved aside) as
    one line each.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if sys.stderr.isatty():  # a user waiting at a terminal is told why the first run takes long
        from .. import simulate as _sim

        _sim.compile_notice = _compile_line
    try:
        with _procs.stop_signals(hard_exit=argv is None), _one_line_warnings(args.command):
            return int(args.func(args) or 0)
    except AgclabError as e:
        head, *rest = _error_lines(e)
        print(f"agclab {args.command}: error: {head}", file=sys.stderr)
        for line in rest:   # the errors of a file reported together, one line each
            print(f"  {line}", file=sys.stderr)
        return 2
    except MemoryError as e:  # an allocation the estimates did not foresee
        print(f"agclab {args.command}: error: not enough memory ({one_line(e) or 'MemoryError'}); ask for less "
              "(a shorter --horizon, a larger --stride, fewer --samples, --runs or --pop)", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:  # Ctrl-C, or SIGTERM (agclab._procs.Terminated)
        print(_procs.interrupted_message(e), file=sys.stderr)
        return _procs.exit_status(e)  # 130, 143


def _compile_line(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _error_lines(e: AgclabError) -> list[str]:
    """What the command line prints of a user error: one line, or for a
    :class:`~agclab.errors.ConfigError` that collects several errors of a file, the count
    (``FILE: 3 errors:``) and then one line per error; each line through
    :func:`~agclab.cli.common.one_line`."""
    errors = getattr(e, "errors", ())
    if len(errors) > 1:
        return [one_line(str(e).split("\n", 1)[0]), *(one_line(x.line) for x in errors)]
    return [one_line(e)]


@contextlib.contextmanager
def _one_line_warnings(command: str):
    """Show agclab's warnings as ``agclab COMMAND: warning: ...`` (others as usual)."""
    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, AgclabWarning):
            print(f"agclab {command}: warning: {one_line(message)}", file=sys.stderr if file is None else file)
        else:
            shown(message, category, filename, lineno, file, line)

    with warnings.catch_warnings():
        warnings.simplefilter("always", AgclabWarning)
        warnings.showwarning = show
        yield


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
