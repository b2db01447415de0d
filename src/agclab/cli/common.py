"""What the subcommands share: the parser class, the choices, argument groups and the
turning of arguments into library objects (system, controllers, load, decision vector).

Strings are parsed here and nowhere deeper: the library works with enums, dataclasses
and component classes.
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import sys
from pathlib import Path

import numpy as np

from ..components.base import Role as _Role
from ..components.registry import builtin as _builtin
from ..components.registry import builtin_names as _builtin_names
from ..errors import OptionError, ParameterError
from ..loads import LoadKind as _LK
from ..objectives import Objective as _OB

__all__ = ["Parser", "one_line", "CONTROLLER_CHOICES", "TUNABLE_CONTROLLER_CHOICES", "LOAD_CHOICES",
           "OBJECTIVE_CHOICES", "add_source_args", "add_params_args", "add_controller_arg",
           "system_from_args", "load_from_args", "params_from_args", "controllers_from_args",
           "controller_label", "parse_band", "finite_or_none", "add_plant_args", "plant_from_args",
           "STORAGE_CHOICES", "add_bounds_args", "parse_bound", "parse_fix", "tuning_inputs_from_args",
           "tuning_layers", "display_label", "add_facts_arg", "facts_note", "add_load_csv_mode_arg",
           "load_csv_from_args",
           "add_loop_args", "add_time_args", "add_interconnection_args", "add_parallel_args", "add_tuning_load_args",
           "command_parser", "public", "print_json", "print_result", "add_study_args"]


def _choices(enum) -> tuple[str, ...]:
    return tuple(m.value for m in enum)


#: Command-line spellings, derived from the component registry and the library's enums
#: (the only place strings live).
CONTROLLER_CHOICES = _builtin_names(_Role.CONTROLLER)
#: the built-in controllers with something to tune (all but ``none``)
TUNABLE_CONTROLLER_CHOICES = tuple(c for c in CONTROLLER_CHOICES
                                   if _builtin(_Role.CONTROLLER, c).declared_parameters())
LOAD_CHOICES = _choices(_LK)
OBJECTIVE_CHOICES = _choices(_OB)
STORAGE_CHOICES = _builtin_names(_Role.STORAGE)


def one_line(text: str) -> str:
    """``text`` on one line: line breaks and other control characters (a typed
    argument may hold them) shown as escapes."""
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in str(text))


class Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line and exit status 2."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {one_line(message)}\n")


def add_source_args(p, required: bool = False) -> None:
    """``--study NAME | --config FILE.toml`` (read by :func:`system_from_args`)."""
    src = p.add_mutually_exclusive_group(required=required)
    src.add_argument("--study", metavar="NAME", default=None,
                     help="a built-in system (default seed-paper: spec sections 1-4)")
    src.add_argument("--config", metavar="FILE.toml", help="a system description in TOML (see README)")


def add_facts_arg(p, help: str = "put the system's FACTS devices in the loop") -> None:
    """``--facts`` (alias ``--ipfc``) and ``--no-facts``, both to ``args.ipfc``: True, False,
    or None when neither is given (read by :func:`facts_note`)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--facts", "--ipfc", dest="ipfc", action="store_true", default=None,
                   help=help + " (--ipfc is the same option)")
    g.add_argument("--no-facts", dest="ipfc", action="store_false",
                   help="leave the system's FACTS devices out of the loop (the default), without the note "
                        "a --config file with [[facts]] gets")


def facts_note(args, system) -> str | None:
    """The one-line note for a user's TOML (``--config``) that declares FACTS devices a run
    leaves out (neither ``--facts`` nor ``--no-facts``), or None.

    The built-in studies get none: their FACTS devices are optional by design (the
    reference study tunes both configurations) and ``agclab studies`` lists them.
    """
    if getattr(args, "ipfc", False) is not None or not getattr(args, "config", None) or not system.facts:
        return None
    names = ", ".join(d.name for d in system.facts)
    return (f"note: {args.config} declares FACTS devices {names}; they are left out of this run "
            "(add --facts to include them, --no-facts to silence this note)")


def add_plant_args(p) -> None:
    """``--storage KIND|none`` and ``--no-sources`` (read by :func:`plant_from_args`)."""
    p.add_argument("--storage", metavar="KIND", default=None,
                   help=f"energy storage: {', '.join(STORAGE_CHOICES)} puts one such device (default "
                        "parameters) in every area instead of the system's own [[storage]], whose K and T "
                        "are tuned with the rest; 'none' takes the system's storage out of the loop "
                        "(default: the system's [[storage]] devices, always in the loop)")
    p.add_argument("--storage-input", metavar="df|ace", default=None,
                   help="the signal every storage device in the loop acts on: the area's frequency "
                        "deviation (df, K in pu/Hz) or its control error (ace, K in pu/pu); default each "
                        "device's own (df for --storage KIND)")
    p.add_argument("--storage-pmax", type=float, default=None, metavar="PU",
                   help="power limit of every storage device in the loop, pu of its area's capacity "
                        "(0: no limit); default each device's own (none for --storage KIND)")
    p.add_argument("--no-sources", action="store_true",
                   help="take the system's renewable sources ([[sources]]: wind, PV) out of the loop")
    p.add_argument("--agc-period", type=float, default=None, metavar="S",
                   help="sampled AGC: every area's controller samples its inputs every S seconds and holds "
                        "its output (zero-order hold; a whole multiple of --dt); 0: continuous AGC "
                        "(default: the --config file's agc_period, else 0; docs/sampled-agc.md)")


def plant_from_args(args, system):
    """``(system, storage, sources)`` for :func:`agclab.compiled.compile_system`.

    ``--storage KIND`` replaces the system's storage by one KIND device per area
    (:func:`agclab.model.storage_in_every_area`); ``--storage none`` leaves the storage
    out of the loop; ``--no-sources`` the renewable sources.  ``--storage-input`` and
    ``--storage-pmax`` set the input and the power limit of every storage device then in
    the loop (:func:`agclab.model.with_storage_options`).  ``--agc-period S`` sets the
    system's AGC cycle (checked against ``--dt`` here, before any work).
    """
    from ..model import storage_in_every_area, with_storage_options

    system = _with_agc_period(args, system)

    text = getattr(args, "storage", None)
    storage = True
    if text is not None:
        t = text.strip().lower()
        if t == "none":
            storage = False
        else:
            from ..components.registry import resolve
            from ..errors import ComponentError

            try:
                kind = resolve(_Role.STORAGE, text)
            except ComponentError as e:
                raise OptionError(f"--storage: {e}; or 'none'") from None
            system = storage_in_every_area(system, kind)
    inp, pmax = getattr(args, "storage_input", None), getattr(args, "storage_pmax", None)
    if inp is not None or pmax is not None:
        if storage is False or not system.storage:
            what = "--storage none" if storage is False else f"study {system.name!r} has no [[storage]]"
            raise OptionError(f"--storage-input/--storage-pmax: no storage device in the loop ({what}); "
                              "put one in with --storage KIND")
        if inp is not None:
            from ..components.storage import StorageInput

            try:
                inp = StorageInput(inp.strip().lower()).value
            except ValueError:
                raise OptionError(f"--storage-input: {inp!r}; allowed: df (the area's frequency deviation) "
                                  "or ace (its area control error)") from None
        if pmax is not None and not (math.isfinite(pmax) and pmax >= 0.0):
            raise OptionError(f"--storage-pmax: {pmax!r}; need a finite limit >= 0, pu of the area's "
                              "capacity (0: no limit)")
        system = with_storage_options(system, input=inp, Pmax=pmax)
    return system, storage, not getattr(args, "no_sources", False)


def _with_agc_period(args, system):
    """``system`` with ``--agc-period`` applied, its cycle checked against ``--dt``."""
    ts = getattr(args, "agc_period", None)
    if ts is not None:
        if not (math.isfinite(ts) and ts >= 0):
            raise OptionError(f"--agc-period: {ts!r}; need the AGC cycle in seconds, a finite number >= 0 "
                              "(0: continuous AGC), e.g. --agc-period 2")
        system = system.replace(agc_period=float(ts))
    dt = getattr(args, "dt", None)
    if system.agc_period > 0 and dt is not None:
        from ..simulate import check_agc_period

        try:
            check_agc_period(system.agc_period, dt, getattr(args, "substeps", 1) or 1)
        except ParameterError as e:
            raise OptionError(f"--agc-period/--dt: {e}") from None
    return system


def add_controller_arg(p, what: str = "secondary controller in every area") -> None:
    """``--controller KIND`` (read by :func:`controllers_from_args`)."""
    p.add_argument("--controller", metavar="KIND", default=None,
                   help=f"{what}: {', '.join(CONTROLLER_CHOICES)}, an installed plugin's name, or a "
                        "class of your own as path/to/file.py:ClassName or package.module:ClassName "
                        "(default: each area's [areas.controller] of the --config file)")


def controllers_from_args(args, system, **options):
    """The controller of ``--controller`` (one for every area), or None for the areas' own.

    ``options`` are the controller's options from the command line (``derivative``,
    ``N``, ``saturate``, ``tune_mf``); they need ``--controller``.
    """
    from ..controllers import controller_spec

    text = getattr(args, "controller", None)
    if text is None:
        missing = [a.name for a in system.areas if a.controller is None]
        if missing:
            raise OptionError(f"--controller is required: the system {system.name!r} names no controller "
                              f"for {', '.join(missing)} (give --controller, or an [areas.controller] table "
                              "for every area in the TOML file)")
        if options:
            raise OptionError(f"{', '.join('--' + k.replace('_', '-') for k in options)} need(s) --controller "
                              "(the areas' own controllers take their options from the TOML file)")
        return None
    from ..controllers import controller_class

    cls = controller_class(text)
    declared = {**cls.declared_parameters(), **cls.declared_options()}
    for name in options:
        if name not in declared:  # a flag of another controller: say which ones take it
            takers = [n for n in CONTROLLER_CHOICES if name in {**_builtin(_Role.CONTROLLER, n).declared_parameters(),
                                                               **_builtin(_Role.CONTROLLER, n).declared_options()}]
            who = f"{', '.join(takers[:-1])} or {takers[-1]}" if len(takers) > 1 else "".join(takers) or "none"
            raise OptionError(f"{_FLAGS.get(name, name)} applies to --controller {who} only "
                              f"(a controller that declares {name}), not to {text}")
    return controller_spec(cls, **options)


#: the command line's flag of each controller option it sets
_FLAGS = {"derivative": "--derivative", "N": "--N", "saturate": "--no-saturation", "tune_mf": "--tune-mf"}


def display_label(label: str) -> str:
    """How a table or a headline shows a controller: a built-in's name in capitals (PI,
    FOPID), a user's class (``examples/my_pi.py:MyPI``) or a mixture as written."""
    parts = str(label).split(",")
    return ",".join(p.upper() if p in CONTROLLER_CHOICES else p for p in parts)


def controller_label(spec, system) -> str:
    """How the output names the controller: its name, or the areas' names joined by commas."""
    if spec is not None:
        return getattr(spec, "label", None) or spec.name
    names = [a.controller.name for a in system.areas]
    return names[0] if len(set(names)) == 1 else ",".join(names)


def command_parser(subparsers, name: str, doc: str | None) -> argparse.ArgumentParser:
    """The parser of subcommand ``name``, its texts from ``doc``, the docstring of the function
    that adds it: the first paragraph is the help ``agclab --help`` lists beside the name, the
    others the description ``agclab NAME --help`` prints (argparse wraps both to the terminal).
    Under ``python -OO`` (no docstrings) the command has neither."""
    paras = [" ".join(t.split()) for t in inspect.cleandoc(doc or "").split("\n\n") if t.strip()]
    return subparsers.add_parser(name, help=paras[0] if paras else None, description=" ".join(paras[1:]) or None)


def add_params_args(p) -> None:
    """``--params V1,V2,... | --params-file FILE.json`` (read by :func:`params_from_args`)."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--params", metavar="V1,V2,...",
                   help="the decision vector in the layout's order: controller gains area by area, "
                        "then each FACTS device's parameters (T, ka, kb for an IPFC)")
    g.add_argument("--params-file", metavar="FILE.json",
                   help="a JSON object of named parameters (area1.K1, ipfc1.T, ...); a tune result "
                        "(best.json, or the --json output) works too")


def system_from_args(args):
    """The :class:`~agclab.model.System` named by ``--study`` or ``--config``."""
    if getattr(args, "config", None):
        import sys

        from ..config import load_system

        system = load_system(args.config)
        note = facts_note(args, system)
        if note is not None:
            cmd = getattr(args, "command", None)
            print(f"agclab{' ' + cmd if cmd else ''}: {one_line(note)}", file=sys.stderr)
        return system
    from ..builtin import load_builtin

    return load_builtin(getattr(args, "study", None) or "seed-paper")


def add_load_csv_mode_arg(p) -> None:
    """``--load-csv-mode linear|hold`` (read by :func:`load_csv_from_args`)."""
    from ..loads import LoadInterpolation

    p.add_argument("--load-csv-mode", choices=_choices(LoadInterpolation), default=None,
                   help="how --load-csv fills the time between samples: linear (default, a straight line) "
                        "or hold (each sample's value until the next: sample-and-hold, as SCADA records); "
                        "a time given twice is a step in either")


def add_loop_args(p, *, required: bool = False, controller: str = "secondary controller in every area",
                  facts: str = "put the system's FACTS devices in the loop", tuned: bool = False) -> None:
    """The loop a command runs: :func:`add_source_args` (``required``), :func:`add_controller_arg`
    (``controller`` says what it is), :func:`add_facts_arg` (``facts``), :func:`add_plant_args`;
    then :func:`add_bounds_args` when the loop is ``tuned``, else :func:`add_params_args` (the
    decision vector given)."""
    add_source_args(p, required=required)
    add_controller_arg(p, controller)
    add_facts_arg(p, facts)
    add_plant_args(p)
    (add_bounds_args if tuned else add_params_args)(p)


def add_time_args(p, *, horizon: float | None = 50.0) -> None:
    """``--horizon SECONDS`` (default ``horizon``; None: the command declares its own) and
    ``--dt SECONDS``."""
    if horizon is not None:
        p.add_argument("--horizon", type=float, default=horizon, metavar="SECONDS",
                       help=f"simulated time (default {horizon:g} s)")
    p.add_argument("--dt", type=float, default=0.01, metavar="SECONDS", help="RK4 step (default 0.01 s)")


def add_interconnection_args(p, what: str) -> None:
    """``--interconnection NAME`` (choices and epsilon1 from :class:`agclab.standards.Interconnection`)
    and ``--epsilon1 HZ``; ``what`` says what the interconnection's epsilon1 is used for."""
    from ..standards import Interconnection

    eps = ", ".join(f"{ic.value} {ic.epsilon1_hz:g}" for ic in Interconnection)
    p.add_argument("--interconnection", choices=_choices(Interconnection), default=Interconnection.EASTERN.value,
                   help=f"the interconnection whose NERC epsilon1 {what} (default eastern; Hz: {eps})")
    p.add_argument("--epsilon1", type=float, default=None, metavar="HZ",
                   help="epsilon1 of CPS1 and BAAL, Hz (overrides --interconnection's)")


def add_parallel_args(p, workers_help: str = "local worker processes (default: one per core; 1 = this process)",
                      ) -> None:
    """``--workers N`` or ``--dask ADDRESS|local`` (not both)."""
    par = p.add_mutually_exclusive_group()
    par.add_argument("--workers", type=int, default=None, metavar="N", help=workers_help)
    par.add_argument("--dask", default=None, metavar="ADDRESS|local",
                     help="run on a Dask scheduler, or 'local' for a LocalCluster")


def add_study_args(p, *, runs: int | None, runs_help: str, pop: int | None, pop_help: str, seed_help: str,
                   out_help: str, resume_help: str, generations: int | None = None,
                   generations_help: str | None = None, out_default: str | None = None,
                   out_required: bool = False) -> None:
    """A study's budget and folder, spelt the same by every command that runs one: ``--runs
    N``, ``--pop NP``, ``--generations G`` (with ``generations_help``), ``--seed S``, ``--out
    DIR`` and ``--resume``; the defaults and the help are the command's own."""
    p.add_argument("--runs", type=int, default=runs, metavar="N", help=runs_help)
    p.add_argument("--pop", type=int, default=pop, metavar="NP", help=pop_help)
    if generations_help is not None:
        p.add_argument("--generations", type=int, default=generations, metavar="G", help=generations_help)
    p.add_argument("--seed", type=int, default=0, metavar="S", help=seed_help)
    p.add_argument("--out", default=out_default, required=out_required, metavar="DIR", help=out_help)
    p.add_argument("--resume", action="store_true", help=resume_help)


def public(doc: dict) -> dict:
    """A result document without its in-memory extras (keys that start with ``_``, such as
    trajectories): what a command prints with ``--json`` and writes as its JSON file."""
    return {k: v for k, v in doc.items() if not k.startswith("_")}


def print_json(doc) -> None:
    """A command's ``--json`` output: ``doc`` as one line of strict JSON (no NaN or inf)."""
    sys.stdout.write(json.dumps(doc, allow_nan=False) + "\n")


def print_result(doc: dict, as_json: bool, human) -> int:
    """Print a command's result document and return the exit status (0).

    With ``--json`` (``as_json``) the document as one line of strict JSON, without its
    in-memory extras (:func:`public`); otherwise ``human(doc)`` prints it for a person.
    """
    if as_json:
        print_json(public(doc))
    else:
        human(doc)
    return 0


def add_tuning_load_args(g) -> None:
    """The load and time of a tuning problem (``tune``, ``benchmark-optimizers``): ``--load``,
    ``--load-csv`` with ``--load-csv-mode``, ``--load-seed``, ``--horizon``, ``--dt``."""
    g.add_argument("--load", choices=LOAD_CHOICES, default="step", help="load scenario (default: the paper's step)")
    g.add_argument("--load-csv", metavar="FILE", help="load time series per area from CSV (instead of --load)")
    add_load_csv_mode_arg(g)
    g.add_argument("--load-seed", type=int, default=0, metavar="N",
                   help="seed of a random load scenario, as simulate's --seed (default 0)")
    add_time_args(g)


def load_csv_from_args(args, system):
    """The :class:`~agclab.loads.LoadScenario` of ``--load-csv`` (and ``--load-csv-mode``), or None."""
    from ..loads import LoadInterpolation, load_csv

    mode = getattr(args, "load_csv_mode", None)
    if not getattr(args, "load_csv", None):
        if mode is not None:
            raise OptionError(f"--load-csv-mode {mode}: needs --load-csv FILE (the named load scenarios have "
                              "no samples to interpolate)")
        return None
    return load_csv(args.load_csv, system.n_areas, LoadInterpolation(mode or "linear"))


def load_from_args(args, system, seed_attr: str = "seed"):
    """The :class:`~agclab.loads.LoadScenario` of ``--load``/``--load-csv`` and the seed."""
    csv_load = load_csv_from_args(args, system)
    if csv_load is not None:
        return csv_load
    from ..loads import LoadKind

    kind = LoadKind.parse(args.load)
    return study_load(kind, system, seed=getattr(args, seed_attr), horizon=args.horizon)


def study_load(kind, system, seed: int = 0, horizon: float = 50.0):
    """A named load scenario for ``system``: for ``step`` the study's step
    (:func:`agclab.loads.study_step`: its own ``step_load``, e.g. ``two-area-nonreheat``'s
    0.1 pu in area 1; the paper's for three areas; else 0.1 pu in area 1, as
    :func:`agclab.tuning.problem.build_problem`), the regulation disturbance with the
    system's ``[regulation]`` settings for ``regulation``, else the paper's scenarios."""
    from ..loads import LoadKind, paper_load, step_load, study_step

    if kind is LoadKind.REGULATION:
        from ..regulation import regulation_load

        return regulation_load(system.n_areas, seed=seed, horizon=horizon, spec=system.regulation)

    if kind is LoadKind.STEP and (system.step_load is not None or system.n_areas != 3):
        amps = study_step(system.n_areas, system.step_load)
        return step_load(amps, label="step " + "/".join(f"{a:g}" for a in amps) + " pu at t = 0")
    return paper_load(kind, n_areas=system.n_areas, seed=seed, horizon=horizon)


def parse_band(text: str):
    """``2%``/``5%`` (relative to max|y|) or ``abs:0.0005`` -> :class:`SettlingBand`."""
    from ..metrics import BandKind, SettlingBand

    t = text.strip().lower()
    try:
        if t.endswith("%"):
            return SettlingBand(BandKind.RELATIVE, float(t[:-1]) / 100.0)
        if t.startswith("abs:"):
            return SettlingBand(BandKind.ABSOLUTE, float(t[4:]))
    except ValueError:
        pass
    raise OptionError(f"--band {text!r}: use a percentage such as 2% or 5%, or abs:VALUE such as abs:0.0005")


def params_from_args(args, layout, system, controller: str | None, ipfc: bool) -> np.ndarray:
    """The decision vector of ``--params`` / ``--params-file``, else the paper's or the defaults.

    ``layout`` is the compiled system's :class:`~agclab.layout.DecisionLayout`, or the
    :class:`~agclab.compiled.CompiledSystem` itself: then a given value outside its
    parameter's valid range (a FOPID's ``lam`` = 1.3) is refused with the range.
    """
    compiled = None
    if hasattr(layout, "layout") and hasattr(layout, "blocks"):
        compiled, layout = layout, layout.layout
    x = _given_params(args, layout)
    if x is not None:
        if compiled is not None:
            _check_valid(compiled, x, "--params" if args.params is not None else args.params_file)
        return x
    if system.name in ("seed-paper", "seed-paper-res"):  # the paper's gains (the same plant), where printed
        from ..builtin import paper_gains

        g = paper_gains(controller, ipfc)
        if g is not None:
            return layout.vector(g)
    return layout.vector(None)


def _check_valid(compiled, x, where) -> None:
    """Refuse a decision value outside its parameter's declared valid range."""
    from ..tuning.bounds import describe_valid_range, decision_params, in_valid_range

    decl = decision_params(compiled)
    for n, v in zip(compiled.layout.names, x):
        p = decl.get(n)
        if not in_valid_range(p, float(v)):
            r = p.describe_range()
            raise ParameterError(f"{where}: {n} = {float(v):g} is outside its valid range {describe_valid_range(p)}; "
                                 f"give a value {'in ' if r[:1] in '[(' else ''}{r}")


def _given_params(args, layout):
    """The decision vector the command line gives (``--params`` / ``--params-file``), or None."""
    if args.params is not None:
        try:
            vals = [float(v) for v in args.params.split(",") if v.strip() != ""]
        except ValueError:
            raise ParameterError(f"--params must be comma-separated numbers, got {args.params!r}") from None
        if len(vals) != layout.size:
            raise ParameterError(
                f"--params: expected {layout.size} values ({', '.join(layout.names)}), got {len(vals)}")
        return layout.vector(vals)
    if args.params_file is not None:
        from .._io import read_bytes_limited

        p = Path(args.params_file)
        raw = read_bytes_limited(p, "parameters file", 64 << 20, ParameterError)
        try:
            data = json.loads(raw.decode("utf-8"))
        except UnicodeDecodeError:
            raise ParameterError(f"{p}: not UTF-8 text; expected a JSON object of named parameters") from None
        except json.JSONDecodeError as e:
            raise ParameterError(f"{p}: not valid JSON ({e.msg}, line {e.lineno})") from None
        except RecursionError:
            raise ParameterError(f"{p}: not valid JSON (nested too deeply)") from None
        # accept a plain {name: value} object, or a tune result with "params" / "best.params"
        if isinstance(data, dict) and "best" in data and isinstance(data["best"], dict):
            data = data["best"]
        if isinstance(data, dict) and isinstance(data.get("params"), dict):
            data = data["params"]
        if not isinstance(data, dict):
            raise ParameterError(f"{p}: expected a JSON object of named parameters")
        if isinstance(data.get("tuning"), dict):  # best.json's record of its bounds and fixed values
            data = {k: v for k, v in data.items() if k != "tuning"}
        if isinstance(data.get("standards"), dict):  # best.json's scores of a standards objective (cps1)
            data = {k: v for k, v in data.items() if k != "standards"}
        unknown = [k for k in data if k not in layout.names]
        if unknown:
            raise ParameterError(
                f"{p}: unknown parameter(s) {', '.join(unknown)}; this configuration has: "
                f"{', '.join(layout.names)}")
        return layout.vector(data)
    return None


def finite_or_none(x):
    """``float(x)`` when finite, else None (strict JSON has no inf or NaN)."""
    return float(x) if x is not None and math.isfinite(x) else None


# --------------------------------------------------------------------------- bounds, fixed values


def add_bounds_args(p) -> None:
    """``--bounds NAME=LO:HI`` and ``--fix NAME=VALUE``, each repeatable (read by
    :func:`tuning_inputs_from_args`)."""
    p.add_argument("--bounds", action="append", default=None, metavar="NAME=LO:HI",
                   help="tune NAME within [LO, HI] instead of its default bounds; NAME is a decision-vector "
                        "name (area1.KI, ipfc1.T) or a glob over them ('area*.KI=0:5'); repeatable; "
                        "overrides the --config file's [tuning.bounds]")
    p.add_argument("--fix", action="append", default=None, metavar="NAME=VALUE",
                   help="do not tune NAME (a name or a glob, 'ipfc*.T=0.1'): hold it at VALUE; repeatable; "
                        "overrides the --config file's [tuning.fixed]")


def _number(text: str):
    try:
        return float(text.strip())
    except ValueError:
        return None


def parse_bound(text: str, flag: str = "--bounds"):
    """``NAME=LO:HI`` -> :class:`~agclab.tuning.bounds.BoundSpec` (checked against a problem later)."""
    from ..errors import BoundsError
    from ..tuning.bounds import BoundSpec

    where = f"{flag} {one_line(repr(text))}"
    name, eq, rng = str(text).partition("=")
    lo_t, colon, hi_t = rng.partition(":")
    lo, hi = _number(lo_t), _number(hi_t)
    if not (eq and colon and name.strip() and lo is not None and hi is not None and ":" not in hi_t):
        raise BoundsError(f"{where}: expected NAME=LO:HI (a decision-vector name or a glob, then two numbers), "
                          f"e.g. {flag} 'area*.KI=0:5'")
    return BoundSpec(name.strip(), lo, hi, where)


def parse_fix(text: str, flag: str = "--fix"):
    """``NAME=VALUE`` -> :class:`~agclab.tuning.bounds.FixSpec` (checked against a problem later)."""
    from ..errors import BoundsError
    from ..tuning.bounds import FixSpec

    where = f"{flag} {one_line(repr(text))}"
    name, eq, val = str(text).partition("=")
    v = _number(val)
    if not (eq and name.strip() and v is not None):
        raise BoundsError(f"{where}: expected NAME=VALUE (a decision-vector name or a glob, then a number), "
                          f"e.g. {flag} 'ipfc*.T=0.1'")
    return FixSpec(name.strip(), v, where)


def tuning_inputs_from_args(args):
    """The command line's bounds and fixed values (:class:`~agclab.tuning.bounds.TuningInputs`)."""
    from ..tuning.bounds import TuningInputs

    return TuningInputs(bounds=tuple(parse_bound(t) for t in getattr(args, "bounds", None) or ()),
                        fixed=tuple(parse_fix(t) for t in getattr(args, "fix", None) or ()))


def tuning_layers(args) -> tuple:
    """The bounds and fixed values of a tuning command, lowest precedence first: the
    ``--config`` file's ``[tuning]`` table, then ``--bounds`` / ``--fix``."""
    layers = []
    if getattr(args, "config", None):
        from ..config import load_tuning

        layers.append(load_tuning(args.config))
    layers.append(tuning_inputs_from_args(args))
    return tuple(layers)


def add_units_arg(p) -> None:
    p.add_argument("--units", choices=("pu", "mw"), default=None,
                   help="power signals, their metrics and files in pu of each area's rating (default) or in MW "
                        "from each area's Pr (frequencies stay in Hz); overrides a --config file's "
                        "[output] units")


def units_from_args(args):
    """The :class:`~agclab.units.Units` of a command: ``--units``, else the ``--config`` file's
    ``[output] units``, else per unit."""
    from ..units import Units

    if getattr(args, "units", None) is not None:
        return Units.parse(args.units, "--units")
    if getattr(args, "config", None):
        from ..config import load_output_units

        u = load_output_units(args.config)
        if u is not None:
            return u
    return Units.PU
