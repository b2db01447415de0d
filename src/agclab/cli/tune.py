"""``agclab tune`` and ``agclab compare``: argument parsers and handlers."""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any, Mapping

from agclab.errors import OptionError

__all__ = ["add_tune_parser", "add_compare_parser", "cmd_tune", "cmd_compare", "problem_from_args",
           "settings_from_args", "parse_objectives"]

from .common import OBJECTIVE_CHOICES as _OBJECTIVES
from .common import (add_interconnection_args, add_loop_args, add_parallel_args, add_study_args, add_tuning_load_args,
                     controllers_from_args, load_csv_from_args, plant_from_args, study_load, system_from_args,
                     tuning_layers)
from .common import command_parser, print_json
#: the standards objectives (agclab.tuning.standards: computed from a trajectory record)
_STANDARDS = ("cps1",)
_STRATEGIES = {"rand1bin": "RAND_1_BIN", "best1bin": "BEST_1_BIN",
               "current-to-best1bin": "CURRENT_TO_BEST_1_BIN"}
_FMODES = ("constant", "dither", "dither-individual", "fuzzy")


def add_tune_parser(subparsers) -> argparse.ArgumentParser:
    """tune a controller (and FACTS devices) with DE, PSO, nevergrad, pymoo or cma over many seeded
    runs

    Tune the controller gains (and, with --ipfc, the IPFC parameters) of a system by differential
    evolution (default: the paper's DE/rand/1/bin, NP = 50, 100 generations, F = 0.5, CR = 0.98),
    PSO, or an optimiser of nevergrad, pymoo or cma (pip install 'agclab[optimizers]'), over N
    independent seeded runs. Each finished run is appended to OUT/runs.jsonl; OUT/best.json holds
    the best gains for 'agclab simulate --params-file'. With --objectives (two or three objectives)
    it runs a Pareto optimiser (pymoo's NSGA-II for two, NSGA-III for three) and writes the front to
    OUT/pareto.json and OUT/pareto.png/.svg, and its knee point to OUT/best.json.
    """
    p = command_parser(subparsers, "tune", add_tune_parser.__doc__)
    add_loop_args(p, required=True, facts="put the system's FACTS devices in the loop and tune their parameters",
                  tuned=True)
    p.add_argument("--optimizer", default=None, metavar="NAME",
                   help="de (default), pso, cma, nevergrad:NAME (any optimiser in nevergrad's registry, "
                        "e.g. NGOpt, CMA, TwoPointsDE, PSO), pymoo:NAME (GA, DE, PSO, CMAES, ES, NSGA2, ...) "
                        "or a registered user family; --pop is the batch / population size, the budget "
                        "--max-evaluations (default NP x (G + 1)). With --objectives: pymoo:NSGA2 (default "
                        "for two objectives), pymoo:NSGA3 (default for three), pymoo:UNSGA3, pymoo:SMSEMOA, "
                        "pymoo:AGEMOEA, pymoo:SPEA2")
    p.add_argument("--objective", choices=_OBJECTIVES + _STANDARDS, default=None,
                   help="integral index to minimise (default itae; itae_ft: frequency-and-tie form), or cps1: "
                        "maximise the worst area's NERC CPS1 (%%) from clock-minute averages (needs --horizon >= "
                        "120 and a varying load, e.g. --load regulation; docs/sampled-agc.md)")
    p.add_argument("--objectives", metavar="A,B[,C]", default=None,
                   help=f"two or three objectives to trade off ({', '.join(_OBJECTIVES + _STANDARDS)}), e.g. "
                        "itae,effort or itae,cps1: a Pareto front instead of one best")
    add_interconnection_args(p, "scores cps1 with, as simulate --standards")
    p.add_argument("--knee-tol", type=float, default=1e-3, metavar="TOL",
                   help="with --objectives: the knee is chosen among the front points that are stable and end "
                        "with |df| (Hz) and |ACE| (pu) at most TOL at the horizon (default 1e-3)")
    add_study_args(p, runs=30, runs_help="independent runs (default 30, as the paper)",
                   pop=50, pop_help="population / swarm / batch size (default 50)",
                   generations=100, generations_help="generations / iterations per run (default 100)",
                   seed_help="study seed; run seeds are derived from it (default 0)",
                   out_help="output folder for study.json, runs.jsonl, summary.json, best.json",
                   resume_help="keep the runs already in DIR/runs.jsonl and run only the missing ones")
    add_parallel_args(p)
    p.add_argument("--lockstep", type=int, metavar="K",
                   help="at most K runs per lockstep group, sharing one simulator call per "
                        "generation (default 10; 1 = one run at a time): the same results, "
                        "less time")
    p.add_argument("--json", action="store_true",
                   help="print the summary as one JSON object")
    g = p.add_argument_group("further options")
    add_tuning_load_args(g)
    g.add_argument("--strategy", choices=tuple(_STRATEGIES), default="rand1bin",
                   help="DE strategy (default rand1bin)")
    g.add_argument("--f-mode", choices=_FMODES, default="constant",
                   help="DE scale factor: constant F (default), dithered or fuzzy-adapted")
    g.add_argument("--pso-variant", choices=("inertia", "constriction"), default="inertia",
                   help="PSO: inertia 0.9 -> 0.4, c = 2 (default) or constriction")
    g.add_argument("--max-evaluations", type=int, metavar="E",
                   help="evaluation budget per run")
    g.add_argument("--target", type=float, metavar="J",
                   help="stop a run once its best objective is at or below J")
    g.add_argument("--tune-mf", action="store_true",
                   help="fpid: also tune the membership-function peaks (a_e1, a_e2, a_y per area)")
    g.add_argument("--no-early-termination", action="store_true",
                   help="simulate every trial to the end (same results, slower)")
    r = p.add_argument_group("robust tuning (evaluate every candidate on a set of plants)")
    r.add_argument("--robust", metavar="P1,P2,...|all",
                   help="plant parameters to perturb one at a time in every area (Tg, Tt, Tr, Kr, "
                        "Tp, Kp, R, B, T, or 'all': every parameter of the areas, the units present and the "
                        "lines; also any other plant parameter by its generic name, "
                        "e.g. penetration of the renewable sources, or its full name, wind1.penetration); "
                        "the plant set is the nominal plant plus each parameter at -/+ --robust-change")
    r.add_argument("--robust-change", type=float, default=25.0, metavar="PERCENT",
                   help="relative change of each perturbed parameter (default 25 %%)")
    r.add_argument("--aggregate", choices=("worst", "mean"), default="worst",
                   help="objective over the plant set: worst case (default) or mean")
    p.set_defaults(func=cmd_tune)
    return p


def add_compare_parser(subparsers) -> argparse.ArgumentParser:
    """test whether two studies' runs differ (Mann-Whitney U, with effect size)

    Compare the final objectives of the runs in two 'agclab tune --out' folders with a two-sided
    Mann-Whitney U (Wilcoxon rank-sum) test; the effect size is the probability that a run of A ends
    lower than a run of B (Vargha-Delaney A) and the rank-biserial correlation.
    """
    p = command_parser(subparsers, "compare", add_compare_parser.__doc__)
    p.add_argument("dir_a", metavar="DIR_A", help="first study folder")
    p.add_argument("dir_b", metavar="DIR_B", help="second study folder")
    p.add_argument("--alpha", type=float, default=0.05, help="significance level (default 0.05)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.set_defaults(func=cmd_compare)
    return p


# --------------------------------------------------------------------------- tune


def problem_from_args(args):
    """The :class:`TuningProblem` an ``agclab tune`` command line describes."""
    from agclab.loads import LoadKind
    from agclab.tuning.problem import build_problem

    system = system_from_args(args)
    opts = {"tune_mf": True} if getattr(args, "tune_mf", False) else {}
    controller = controllers_from_args(args, system, **opts)  # (--tune-mf on another controller is refused there)
    system, storage, sources = plant_from_args(args, system)
    if (controller is not None and not controller.kind.declared_parameters() and not args.ipfc
            and not (storage and system.storage)):
        raise OptionError("--controller none has nothing to tune; choose a controller or add --ipfc "
                          "(or storage devices)")
    objectives = parse_objectives(args.objectives) if getattr(args, "objectives", None) else ()
    if objectives and getattr(args, "objective", None) is not None:
        raise OptionError("--objective and --objectives: give one objective or a list, not both")
    objective = objectives[0] if objectives else _parse_objective(getattr(args, "objective", None) or "itae")
    standards = _standards_from_args(args, objectives or (objective,))
    load = load_csv_from_args(args, system)
    if load is None:  # the same scenarios as 'agclab simulate' (whose --seed is tune's --load-seed)
        load = study_load(LoadKind.parse(args.load), system, seed=args.load_seed, horizon=args.horizon)
    if standards is not None:
        from agclab.tuning.standards import check_request

        check_request(args.horizon, load, _standards_flag(args))
    facts: Any = False
    if args.ipfc:
        if not system.facts:
            raise OptionError(f"--ipfc: the system {system.name!r} has no FACTS devices")
        facts = True
    extra = {"objectives": objectives} if objectives else {}
    if standards is not None:
        extra["standards"] = standards
    problem = build_problem(system, controller, facts=facts, storage=storage, sources=sources,
                            objective=objective, load=load, horizon=args.horizon, dt=args.dt,
                            early_termination=not args.no_early_termination, **extra)
    from agclab.tuning.bounds import apply_inputs

    problem, _ = apply_inputs(problem, tuning_layers(args))
    if getattr(args, "robust", None):
        from dataclasses import replace

        from agclab.robustness import PARAMETERS, default_parameters, robust_plants
        from agclab.tuning.problem import Aggregate

        from agclab.errors import ParameterError
        from agclab.robustness import parameter_groups

        every = default_parameters(problem.compiled)
        names = every if args.robust.strip().lower() == "all" else tuple(
            n.strip() for n in args.robust.split(",") if n.strip())
        try:  # generic names (Tg, ..., penetration) or full plant names (wind1.penetration)
            groups = parameter_groups(problem.compiled, names)
        except ParameterError as e:
            raise OptionError(f"--robust: {e}; or all ({', '.join(every)})") from None
        empty = [n for n, g in groups.items() if not g and n not in PARAMETERS]
        if empty:
            raise OptionError(f"--robust: no plant parameter of this system is called {', '.join(empty)}")
        c = float(args.robust_change) / 100.0
        if not (0.0 < c < 1.0):
            raise OptionError(f"--robust-change must be a percentage in (0, 100), got {args.robust_change!r}")
        plants = robust_plants(problem.compiled, names, (-c, c))
        problem = replace(problem, plants=tuple(plants), aggregate=Aggregate(args.aggregate))
    return problem


def _parse_objective(text: str):
    """An objective by name: the kernel's (:class:`~agclab.objectives.Objective`) or a
    standards score (:class:`~agclab.tuning.standards.StandardsObjective`, ``cps1``)."""
    from agclab.objectives import Objective
    from agclab.tuning.standards import NAMES as STD, StandardsObjective

    if str(text).strip().lower() in STD:
        return StandardsObjective.parse(text)
    return Objective.parse(text)


def _standards_flag(args) -> str:
    return f"--objectives {args.objectives}" if getattr(args, "objectives", None) else \
        f"--objective {args.objective}"


def _standards_from_args(args, objectives):
    """The StandardsSettings of a command line with a standards objective (else None;
    --interconnection/--epsilon1 without one are refused)."""
    from agclab.tuning.standards import StandardsSettings, is_standards

    e1 = getattr(args, "epsilon1", None)
    ic = getattr(args, "interconnection", None) or "eastern"
    if not any(is_standards(o) for o in objectives):
        if e1 is not None or ic != "eastern":
            raise OptionError("--interconnection/--epsilon1 apply with a standards objective only "
                              "(--objective cps1 or --objectives itae,cps1)")
        return None
    return StandardsSettings(interconnection=ic, epsilon1_hz=e1)


def parse_objectives(text: str):
    """``--objectives itae,effort`` -> (Objective.ITAE, Objective.EFFORT): two or three
    distinct names of :data:`agclab.objectives.NAMES` or of the standards objectives
    (``cps1``, :data:`agclab.tuning.standards.NAMES`)."""
    from agclab.objectives import NAMES as _KN
    from agclab.tuning.standards import NAMES as _SN

    NAMES = _KN + _SN
    allowed = ", ".join(NAMES)
    names = [t.strip().lower() for t in str(text).split(",") if t.strip()]
    unknown = [n for n in names if n not in NAMES]
    if unknown:
        raise OptionError(f"--objectives {text!r}: unknown objective(s) {', '.join(unknown)}; "
                          f"allowed: {allowed}")
    if len(set(names)) != len(names):
        raise OptionError(f"--objectives {text!r}: an objective is named twice; allowed: {allowed}")
    if not 2 <= len(names) <= 3:
        raise OptionError(f"--objectives {text!r}: name two or three objectives separated by commas, "
                          f"e.g. itae,effort (allowed: {allowed}); for one objective use --objective")
    return tuple(_parse_objective(n) for n in names)


def settings_from_args(args, n_objectives: int = 1):
    """Optimizer label and settings of an ``agclab tune`` command line.

    ``--optimizer de|pso`` take the DE/PSO options; any other label (``cma``,
    ``nevergrad:NAME``, ``pymoo:NAME``, a user family) goes to
    :func:`agclab.tuning.optimizer.settings_for` with ``--pop`` as the batch size and
    ``--max-evaluations`` (default NP x (G + 1)) as the exact budget.  With
    ``n_objectives > 1`` (``--objectives``) the default optimiser is NSGA-II for two
    objectives and NSGA-III for three, and the label must name a multi-objective one.
    """
    from agclab.tuning.de import DESettings, FMode, Strategy
    from agclab.tuning.optimizer import settings_for
    from agclab.tuning.pso import PSOSettings, PSOVariant
    from agclab.tuning.result import Optimizer

    if n_objectives > 1:
        from agclab.tuning.pareto import default_pareto_label

        if args.target is not None:
            raise OptionError("--target: a multi-objective study has no target (it stops on its budget)")
        name = str(args.optimizer or default_pareto_label(n_objectives)).strip()
        if args.pop < 1 or args.generations < 0:
            raise OptionError(f"--pop {args.pop} / --generations {args.generations}: need NP >= 1 and G >= 0")
        budget = args.max_evaluations if args.max_evaluations is not None else args.pop * (args.generations + 1)
        s = settings_for(name, pop_size=args.pop, max_evaluations=budget, n_objectives=n_objectives)
        return s.label, s
    name = str(args.optimizer or Optimizer.DE.value).strip()
    if name == Optimizer.DE:
        s = DESettings(pop_size=args.pop, generations=args.generations,
                       strategy=Strategy[_STRATEGIES[args.strategy]], f_mode=FMode(args.f_mode),
                       max_evaluations=args.max_evaluations, target=args.target)
        return Optimizer.DE, s
    if name == Optimizer.PSO:
        s = PSOSettings(swarm_size=args.pop, generations=args.generations,
                        variant=PSOVariant(args.pso_variant), max_evaluations=args.max_evaluations,
                        target=args.target)
        return Optimizer.PSO, s
    if args.pop < 1 or args.generations < 0:
        raise OptionError(f"--pop {args.pop} / --generations {args.generations}: need NP >= 1 and G >= 0")
    budget = args.max_evaluations if args.max_evaluations is not None else args.pop * (args.generations + 1)
    s = settings_for(name, pop_size=args.pop, max_evaluations=budget, target=args.target)
    return s.label, s


class LiveReporter:
    """A rich live line on stderr: runs done, generation, best so far, evaluations/s."""

    wants_generations = True

    def __init__(self, label: str, best_name: str = ""):
        self.label = label
        self.best_name = best_name  # several objectives: "best" is the first one's
        self.live = None

    def start(self, total, done, settings):
        from rich.console import Console
        from rich.live import Live

        self.total, self.done = total, done
        self.G = settings.generations
        self.per_run = settings.expected_evaluations
        self.active: dict[int, tuple[int, int, float]] = {}
        self.evals_done = 0
        self.best = math.inf
        self.t0 = time.perf_counter()
        self._last = 0.0
        self.live = Live(self._render(), console=Console(stderr=True), transient=True,
                         refresh_per_second=8, auto_refresh=False)
        self.live.start()

    def _render(self):
        from rich.text import Text

        el = time.perf_counter() - self.t0
        ev = self.evals_done + sum(a[1] for a in self.active.values())
        gens = sorted(a[0] for a in self.active.values())
        gtxt = (f"gen {gens[0]}-{gens[-1]}/{self.G}" if len(gens) > 1 and gens[0] != gens[-1]
                else f"gen {gens[0]}/{self.G}" if gens else "")
        best = "-" if not math.isfinite(self.best) else f"{self.best:.6g}"
        rate = ev / el if el > 0 else 0.0
        bname = f"best {self.best_name} " if self.best_name else "best "
        return Text(f"{self.label}  runs {self.done}/{self.total}  {gtxt}  {bname}{best}  "
                    f"{rate:,.0f} eval/s  {el:.1f} s")

    def _refresh(self, force=False):
        now = time.perf_counter()
        if self.live is not None and (force or now - self._last > 0.1):
            self._last = now
            self.live.update(self._render(), refresh=True)

    def generation(self, index, generation, evaluations, best):
        self.active[index] = (generation, evaluations, best)
        if best < self.best:
            self.best = best
        self._refresh()

    def run_done(self, record):
        self.active.pop(int(record["run"]), None)
        self.done += 1
        self.evals_done += int(record["evaluations"])
        obj = record.get("objective")
        if obj is not None and obj < self.best:
            self.best = obj
        self._refresh(force=True)

    def close(self):
        if self.live is not None:
            self.live.stop()
            self.live = None


def cmd_tune(args) -> int:
    """Handle ``agclab tune``; returns the exit status (0)."""
    from agclab.tuning.study import run_study

    if args.resume and not args.out:
        raise OptionError("--resume needs --out DIR (the folder of the study to resume)")
    if not (math.isfinite(args.knee_tol) and args.knee_tol > 0):
        raise OptionError(f"--knee-tol: {args.knee_tol:g}; need a positive number (Hz and pu at the horizon)")
    if args.runs < 1:
        raise OptionError(f"--runs: {args.runs}; need an integer >= 1")
    if args.workers is not None and args.workers < 1:
        raise OptionError(f"--workers: {args.workers}; need an integer >= 1")
    if args.lockstep is not None and args.lockstep < 1:
        raise OptionError(f"--lockstep: {args.lockstep}; need an integer >= 1 (runs per group)")
    from agclab.simulate import check_time

    # cheap checks first: nothing is compiled or run for a request that cannot run or an
    # output folder that cannot be written
    check_time(args.horizon, args.dt)
    named = [args.objective or ""] + [t.strip().lower() for t in str(args.objectives or "").split(",")]
    if any(n in _STANDARDS for n in named):  # cheap: before anything is compiled
        from agclab.tuning.standards import MIN_HORIZON_S

        if args.horizon < MIN_HORIZON_S:
            raise OptionError(f"{_standards_flag(args)}: --horizon {args.horizon:g} s is too short for CPS1 "
                              f"(clock-minute averages); pass --horizon {MIN_HORIZON_S:g} or more "
                              "(e.g. --load regulation --horizon 3600)")
        if args.target is not None:
            raise OptionError(f"--target with {_standards_flag(args)}: a standards score has no target; "
                              "leave --target out (the run stops on its budget)")
    if args.out:
        from agclab._io import check_out_dir

        check_out_dir(args.out)
    from .common import tuning_inputs_from_args

    tuning_inputs_from_args(args)  # the text of --bounds / --fix, before anything is compiled
    problem = problem_from_args(args)
    m = problem.n_objectives
    optimizer, settings = settings_from_args(args, m)
    reporter = None
    if sys.stdout.isatty():
        names = sorted({c.name for c in problem.compiled.controllers})
        label = f"{settings.label} {','.join(names)}{'+ipfc' if args.ipfc else ''}"
        if m > 1:
            label += f" {','.join(problem.objective_names)}"
        reporter = LiveReporter(label, problem.objective_names[0] if m > 1 else
                                ("-cps1" if problem.uses_standards else ""))
    res = run_study(problem, settings=settings, runs=args.runs, seed=args.seed, out=args.out,
                    resume=args.resume, workers=args.workers, dask=args.dask, reporter=reporter,
                    lockstep=args.lockstep, knee_tol=args.knee_tol)
    d = res.to_dict()
    if m > 1 and args.out and d["pareto"]:
        from agclab.plot_pareto import save_pareto_plot

        save_pareto_plot(res, args.out)
    if args.json:
        print_json(d)
    elif m > 1:
        _print_pareto(d, res)
    else:
        _print_study(d, res)
    return 0


def _optimizer_title(label: str) -> str:
    """DE, PSO, CMA in capitals as the docs write them; other labels as given (nevergrad:NGOpt)."""
    return label.upper() if label in ("de", "pso", "cma") else label


def _fmt(x) -> str:
    return "unstable" if x is None else f"{x:.6g}"


def _print_study(d: Mapping[str, Any], res) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console(highlight=False)
    s = d["summary"]
    pr = d["problem"]
    std = d.get("summary_" + pr["objective"]) if pr.get("standards") else None
    if std is not None:  # a standards score: the table in % (higher is better), not the minimised -CPS1
        s = {**std, "best": std["best"], "worst": std["worst"]}
    title = (f"{_optimizer_title(d['optimizer'])} on {pr['system']}: {'+'.join(pr['controllers'])}"
             f"{' + ' + ', '.join(pr['devices']) if pr['devices'] else ''}, "
             f"{pr['objective'].upper()}{' of the worst area (%, higher is better)' if std else ''} "
             f"over {pr['horizon']:g} s")
    t = Table(title=title, show_header=True)
    for c in ("runs", "best", "mean", "median", "std", "worst"):
        t.add_column(c, justify="right")
    t.add_row(str(s["n"]), _fmt(s["best"]), _fmt(s["mean"]), _fmt(s["median"]), _fmt(s["std"]),
              _fmt(s["worst"]))
    con.print(t)
    b = d["best"]
    if b.get("stable") is False:
        con.print(f"[red]no run found a stable best[/] (the lowest {pr['objective'].upper()} is {b['verdict']} "
                  "by its verdict); nothing is written as a result (no best.json)")
        con.print(_runs_line(d, res))
        if d.get("out"):
            con.print(f"runs in {d['out']}/ (runs.jsonl, summary.json)")
        return
    sa = b.get("spectral_abscissa")
    vtxt = "" if "verdict" not in b else (f", {b['verdict']}" + (f" (spectral abscissa {sa:.4g} 1/s)"
                                                                 if sa is not None else ""))
    if std is not None:
        areas = (b.get("standards") or {}).get(pr["objective"] + "_areas") or {}
        per = ", ".join(f"{a} {v:.5g}" for a, v in areas.items() if v is not None)
        con.print(f"best run {b['run']} (seed {b['seed']}): {pr['objective'].upper()} = {_fmt(b[pr['objective']])} % "
                  f"(worst area){vtxt}" + (f"; per area: {per}" if per else ""))
    else:
        con.print(f"best run {b['run']} (seed {b['seed']}): {pr['objective'].upper()} = "
                  f"{_fmt(b['objective'])}{vtxt}")
    con.print(_params_table(b["params"]))
    con.print(_runs_line(d, res))
    if d.get("out"):
        con.print(f"results in {d['out']}/ (runs.jsonl, summary.json, best.json)")


def _params_table(params: Mapping[str, float], title: str | None = None):
    """A rich table of the named parameter values (6 significant digits)."""
    from rich.table import Table

    g = Table(title=title)
    g.add_column("parameter")
    g.add_column("value", justify="right")
    for n, v in params.items():
        g.add_row(n, f"{v:.6g}")
    return g


def _runs_line(d: Mapping[str, Any], res) -> str:
    """The study's evaluations, runs (resumed and run now) and wall time, in one line."""
    ran = len(res.runs) - res.resumed
    msg = f"{d['evaluations']:,} evaluations in {len(res.runs)} runs"
    if res.resumed:
        msg += f" ({res.resumed} resumed, {ran} run now)"
    return msg + f"; {d['wall_s']:.2f} s wall"


def _print_pareto(d: Mapping[str, Any], res) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console(highlight=False)
    pr = d["problem"]
    names = d["objectives"]
    s = d["summary"]
    con.print(f"{_optimizer_title(d['optimizer'])} on {pr['system']}: {'+'.join(pr['controllers'])}"
              f"{' + ' + ', '.join(pr['devices']) if pr['devices'] else ''}, "
              f"{' vs '.join(n.upper() for n in names)} over {pr['horizon']:g} s")
    if not d["pareto"]:
        con.print("no stable candidate in any run: the front is empty (no best.json)")
    else:
        t = Table(title=f"Pareto front: {s['front_size']} non-dominated points from {s['n']} run(s) "
                        f"(per run: {', '.join(str(v) for v in s['run_front_sizes'])})")
        t.add_column("")
        for n in names:
            t.add_column(n.upper(), justify="right")
        t.add_row("ideal", *(f"{s['ideal'][n]:.6g}" for n in names))
        t.add_row("nadir", *(f"{s['nadir'][n]:.6g}" for n in names))
        k = d["knee"]
        if k is not None:
            t.add_row(f"knee (run {k['run']})", *(f"{k['objectives'][n]:.6g}" for n in names))
        con.print(t)
        if "settling_points" in s:
            tol = (d.get("best") or {}).get("constraint", {}).get("tolerance", None)
            con.print(f"{s['settling_points']} of {s['front_size']} front points settle (stable, |df| and |ACE| "
                      f"at the horizon within {tol if tol is not None else 'the tolerance'}); the knee is chosen "
                      "among them")
        if k is None:
            con.print("[red]no point of the front settles[/]: no knee, nothing is written as a result "
                      "(no best.json)")
        else:
            con.print(_params_table(k["params"], title="knee point"))
    con.print(_runs_line(d, res))
    if d.get("out"):
        con.print(f"results in {d['out']}/ (pareto.json, pareto.png/.svg, best.json = the knee, runs.jsonl, "
                  "summary.json)")


# --------------------------------------------------------------------------- compare


def cmd_compare(args) -> int:
    """Handle ``agclab compare``; returns the exit status (0)."""
    from agclab.tuning.compare import compare_dirs

    if not (0.0 < args.alpha < 1.0):
        raise OptionError(f"--alpha: {args.alpha}; need a number in (0, 1)")
    c = compare_dirs(args.dir_a, args.dir_b, alpha=args.alpha)
    d = c.to_dict()
    if args.json:
        print_json(d)
        return 0
    from rich.console import Console
    from rich.table import Table

    con = Console(highlight=False)
    t = Table(title=f"{d['objective'].upper() if d['objective'] else 'objective'}: A = {args.dir_a}, B = {args.dir_b}")
    for col in ("", "runs", "best", "median", "mean", "worst"):
        t.add_column(col, justify="right")
    for k in ("a", "b"):
        s = d[k]["summary"]
        t.add_row(k.upper(), str(s["n"]), _fmt(s["best"]), _fmt(s["median"]), _fmt(s["mean"]),
                  _fmt(s["worst"]))
    con.print(t)
    con.print(c.verdict())
    for w in d["info"]:
        con.print(f"info: {w}")
    for w in d["warnings"]:
        con.print(f"note: {w}")
    return 0
