"""``agclab simulate``: one decision vector, objectives and time-domain metrics."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from ..components import signals as sig
from ..errors import OptionError
from .common import (LOAD_CHOICES, add_interconnection_args, add_load_csv_mode_arg, add_loop_args, add_time_args,
                     add_units_arg, controller_label, controllers_from_args, display_label, finite_or_none,
                     load_from_args, params_from_args, parse_band, plant_from_args, system_from_args, units_from_args)
from .common import command_parser, print_result, public

__all__ = ["add_simulate_parser", "simulate_command", "cmd_simulate"]


def simulate_command(args) -> dict[str, Any]:
    """Run ``agclab simulate``; return the JSON document (also used by tests)."""
    from ..compiled import compile_system
    from ..controllers import DerivativeMode
    from ..metrics import SettlingBand, trajectory_metrics
    from ..simulate import simulate_trajectories

    from ..simulate import check_time

    # cheap checks first: nothing is loaded, compiled or simulated for a request that
    # cannot run or an output folder that cannot be written
    n_steps = check_time(args.horizon, args.dt, args.substeps)
    stride = getattr(args, "stride", 1)
    if stride is None:  # bounded memory: a long run records every K-th step
        stride = auto_stride(n_steps)
    if stride < 1:
        raise OptionError(f"--stride: {stride}; need an integer >= 1 (record every K-th step)")
    standards = _standards_settings(args)
    band = parse_band(args.band) if args.band else SettlingBand()
    units = units_from_args(args)
    if args.out:
        from .._io import check_out_dir

        check_out_dir(args.out)
    system = system_from_args(args)
    if args.ipfc and not system.facts:
        raise OptionError(f"--ipfc: the system {system.name!r} has no FACTS devices")
    opts = {}
    if args.derivative:
        opts["derivative"] = DerivativeMode(args.derivative)
    if args.N is not None:
        opts["N"] = args.N
    if args.no_saturation:
        opts["saturate"] = False
    if args.tune_mf:
        opts["tune_mf"] = True
    spec = controllers_from_args(args, system, **opts)  # (a flag of another controller is refused there)
    system, storage, sources = plant_from_args(args, system)
    cs = compile_system(system, spec, facts=bool(args.ipfc), storage=storage, sources=sources)
    label = controller_label(spec, system)
    x = params_from_args(args, cs, system, label, bool(args.ipfc))
    load = load_from_args(args, system)
    tr = simulate_trajectories(cs, x[None, :], load, horizon=args.horizon, dt=args.dt,
                               substeps=args.substeps, stride=stride)
    from ..verdict import loop_verdicts

    # the loop's verdict (eigenvalues of a linear loop, else the trajectory's envelope):
    # "stable" is printed only for an eigenvalue-stable or settled loop
    verdict = loop_verdicts(cs, x[None, :], load, horizon=args.horizon, dt=args.dt, trajectory=tr)[0]
    finished = bool(tr.stable[0])  # ran the whole horizon without diverging
    from ..objectives import NAMES as names
    objectives = {n: (finite_or_none(v) if finished else None) for n, v in zip(names, tr.objectives[0])}
    signals = {}
    # the metrics are measured on the recorded values (the band in pu / Hz); under- and
    # overshoot are values of the signal, so they take its units (settling times do not)
    scale = dict(zip(tr.signal_names, tr.scale(units)))
    for name, m in trajectory_metrics(tr, 0, band=band).items():
        d = m.as_dict()
        for k in ("undershoot", "overshoot"):
            if d.get(k) is not None:
                d[k] = d[k] * scale[name]
        signals[name] = {k: (finite_or_none(v) if finished else None) for k, v in d.items()}
    vd = verdict.as_dict()
    # each area's frequency signal also carries its RoCoF and nadir (issue 20)
    for i in range(len(system.areas)):
        name = sig.df(i)
        if name in signals:
            signals[name].update(_frequency_event(tr, name, finished))
    doc = {
        "stable": verdict.stable,
        "verdict": verdict.verdict.value,
        "verdict_basis": vd["basis"],
        "spectral_abscissa": vd["spectral_abscissa"],
        "zero_modes": vd["zero_modes"],
        "objectives": objectives,
        "signals": signals,
        "params": cs.layout.as_dict(x),
        "system": system.name,
        "controller": label,
        "ipfc": bool(args.ipfc),
        "load": load.label,
        "horizon": args.horizon,
        "dt": args.dt,
        "substeps": args.substeps,
        "stride": stride,
        "units": units.value,
        "signal_units": tr.unit_labels(units),
        "agc_period": system.agc_period,
    }
    if standards is not None:
        doc["standards"] = _standards_doc(tr, system, finished, standards)
        doc["standards_settings"] = {"interconnection": standards["interconnection"].value,
                                     "epsilon1_hz": standards["epsilon1"], "epsilon10_hz": standards["epsilon10"],
                                     "B_s_mw_per_01hz": _bias_sum(system)}
    if cs.storage:
        doc["storage"] = [system.storage[i].name for i in cs.storage]
    if cs.sources:
        doc["sources"] = [system.sources[i].name for i in cs.sources]
    if args.out:
        _write_out(Path(args.out), tr, doc, units)
    doc["_trajectory"] = tr
    return doc


#: Most steps ``simulate`` records without ``--stride``: a longer run records every K-th
#: step, K the smallest that keeps the record within this many rows (an hour at dt =
#: 0.01 s: every 5th step, 0.05 s), so the record's memory does not grow with the horizon:
#: at most 72,001 rows x n_signals x 16 lanes (the kernel records whole blocks) x 8 bytes,
#: 277 MB for FPID + IPFC's 30 signals while the kernel runs, 17 MB kept for one
#: candidate.  Up to 720 s at 0.01 s (the standards' 660 s cases) every step is kept, as
#: before.
AUTO_RECORD_STEPS = 72_000


def auto_stride(n_steps: int) -> int:
    """The default ``--stride`` of a run of ``n_steps`` steps (see :data:`AUTO_RECORD_STEPS`)."""
    return max(1, -(-int(n_steps) // AUTO_RECORD_STEPS))


#: RoCoF window, s (the usual 500 ms of RoCoF relays and grid codes)
ROCOF_WINDOW_S = 0.5


def _frequency_event(tr, name: str, stable: bool) -> dict[str, float | None]:
    """RoCoF (Hz/s, over 0.5 s) and nadir (Hz, signed; its time in s) of one df signal."""
    from ..standards import nadir, rocof

    none = {"rocof_hz_per_s": None, "nadir_hz": None, "t_nadir_s": None}
    if not stable:
        return none
    t, df = tr.t, tr.signal(name)
    v, tv = nadir(t, df)
    r = rocof(t, df, ROCOF_WINDOW_S) if t[-1] - t[0] >= ROCOF_WINDOW_S else None
    return {"rocof_hz_per_s": finite_or_none(r), "nadir_hz": finite_or_none(v), "t_nadir_s": finite_or_none(tv)}


def _positive_hz(value, flag: str, example: str) -> float | None:
    import math

    if value is None:
        return None
    if not (math.isfinite(value) and value > 0):
        raise OptionError(f"{flag}: {value:g}; need a positive frequency in Hz (e.g. {example})")
    return float(value)


def _standards_settings(args) -> dict[str, Any] | None:
    """--standards and its options, checked before any work (None without --standards)."""
    from ..standards import Interconnection

    e1 = _positive_hz(getattr(args, "epsilon1", None), "--epsilon1", "0.018")
    e10 = _positive_hz(getattr(args, "epsilon10", None), "--epsilon10", "0.0073")
    if not getattr(args, "standards", False):
        if e1 is not None or e10 is not None:
            raise OptionError("--epsilon1/--epsilon10 apply with --standards only; add --standards")
        return None
    if args.horizon < 60.0:
        raise OptionError(f"--standards: --horizon {args.horizon:g} s is shorter than one clock minute; CPS1 and "
                          f"BAAL need at least --horizon 60 (CPS2 needs 600)")
    ic = Interconnection(args.interconnection)
    return {"interconnection": ic, "epsilon1": ic.epsilon1_hz if e1 is None else e1, "epsilon10": e10}


def _bias_sum(system) -> float:
    """B_s, MW/0.1 Hz: the sum of the system's areas' biases (the system is the interconnection)."""
    from ..standards import bias_mw_per_01hz

    return float(sum(bias_mw_per_01hz(a.B, a.Pr) for a in system.areas))


def _standards_doc(tr, system, stable: bool, settings: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The "standards" object: per area CPS1, CPS2, L10 and BAAL from the trajectory.

    ACE in MW is the simulator's ACE (pu of the area's rating) times Pr; the frequency
    error is the area's own df (Hz); B_i = -0.1 B Pr from the area's bias B (pu/Hz).
    """
    from ..standards import TEN_MINUTES_S, baal, bias_mw_per_01hz, cps1_details, cps2_details, l10

    e1, e10 = settings["epsilon1"], settings["epsilon10"]
    b_s = _bias_sum(system)
    out: dict[str, dict[str, Any]] = {}
    for i, area in enumerate(system.areas):
        b_i = bias_mw_per_01hz(area.B, area.Pr)
        entry: dict[str, Any] = {"cps1": None, "cps2": None, "l10_mw": None, "baal_minutes": None,
                                 "baal_longest_minutes": None, "baal_compliant": None, "cf": None, "minutes": None,
                                 "cps2_periods": None, "cps2_violations": None, "B_mw_per_01hz": b_i}
        notes = []
        if not stable:
            entry["notes"] = "the closed loop diverged: no scores"
            out[area.name] = entry
            continue
        t = tr.t
        ace_mw = tr.signal(sig.ace(i)) * area.Pr
        df = tr.signal(sig.df(i))
        c1 = cps1_details(t, ace_mw, df, b_i, e1)
        ba = baal(t, ace_mw, df, b_i, e1)
        entry.update(cps1=finite_or_none(c1.cps1_percent), cf=finite_or_none(c1.cf), minutes=c1.minutes,
                     baal_minutes=ba.minutes_beyond, baal_longest_minutes=ba.longest_run_minutes,
                     baal_compliant=ba.compliant)
        if e10 is None:
            notes.append("CPS2 and L10 need epsilon10: give --epsilon10 HZ (agclab has no documented "
                         "per-interconnection value built in)")
        else:
            lim = l10(e10, b_i, b_s)
            entry["l10_mw"] = lim
            if t[-1] < TEN_MINUTES_S * (1 - 1e-9):
                notes.append(f"CPS2 needs a complete clock-ten-minute period; the horizon is {t[-1]:g} s "
                             f"(use --horizon 600 or more)")
            else:
                c2 = cps2_details(t, ace_mw, lim)
                entry.update(cps2=c2.cps2_percent, cps2_periods=c2.periods, cps2_violations=c2.violations)
        notes.append(f"{c1.minutes} clock minute(s), not the 12-month window CPS1 is defined on (CPS2: a month): "
                     f"the scores the area would get if every minute of the window were like these")
        entry["notes"] = "; ".join(notes) if notes else None
        out[area.name] = entry
    return out


def _write_out(out: Path, tr, doc, units) -> None:
    """trajectories.csv (:meth:`~agclab.TrajectoryResult.to_csv`, units in the header),
    metrics.json and response.png/.svg, each written atomically."""
    from .._io import atomic_path, atomic_write_text, make_out_dir

    make_out_dir(out)
    tr.to_csv(out / "trajectories.csv", 0, units)
    atomic_write_text(out / "metrics.json", json.dumps(public(doc), indent=2, allow_nan=False) + "\n")
    from ..plotting import response_plot

    groups = ("df", "tie", "ace") + tuple(g for g in ("storage", "sources") if tr.meta.get(g))
    fig = response_plot(tr, groups=groups, units=units)
    try:
        with atomic_path(out / "response.png") as tmp:
            fig.savefig(tmp, format="png", dpi=120)
        with atomic_path(out / "response.svg") as tmp:
            fig.savefig(tmp, format="svg")
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def _print_table(doc) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console()
    extra = "".join(f" + {', '.join(doc[k])}" for k in ("storage", "sources") if doc.get(k))
    con.print(f"[bold]{doc['system']}[/]: {display_label(doc['controller'])}"
              f"{' + IPFC' if doc['ipfc'] else ''}{extra}, load {doc['load']}, T = {doc['horizon']} s, "
              f"dt = {doc['dt']} s, power in {'MW' if doc.get('units') == 'mw' else 'pu of each area'}")
    sa = doc.get("spectral_abscissa")
    why = (f" (eigenvalues: spectral abscissa {sa:.5g} 1/s)" if sa is not None
           else f" ({doc.get('verdict_basis', 'trajectory')})")
    if doc["verdict"] == "diverged":
        con.print("[red]diverged[/]: the simulation diverged; no objectives")
    elif not doc["stable"]:
        con.print(f"[red]not stable: {doc['verdict']}[/]{why}; the objectives below are those of this "
                  "horizon only")
    else:
        con.print(f"[green]{doc['verdict']}[/]{why}")
    if doc["verdict"] != "diverged":
        t = Table(title="objectives")
        for k in doc["objectives"]:
            t.add_column(k.upper(), justify="right")
        t.add_row(*(f"{v:.6g}" for v in doc["objectives"].values()))
        con.print(t)
    t = Table(title="time-domain metrics")
    for c in ("signal", "unit", "settling time (s)", "undershoot", "overshoot"):
        t.add_column(c, justify="right")
    su = doc.get("signal_units", {})
    for name, m in doc["signals"].items():
        ts = m["settling_time"]
        ts = f"{ts:.5g}" if ts is not None else ("not settled" if m["undershoot"] is not None else "-")
        t.add_row(name, su.get(name, ""), ts,
                  *("-" if m[k] is None else f"{m[k]:.5g}" for k in ("undershoot", "overshoot")))
    con.print(t)
    if doc.get("standards"):
        t = Table(title=f"NERC BAL-001 ({doc['standards_settings']['interconnection']}, "
                        f"epsilon1 = {doc['standards_settings']['epsilon1_hz']:g} Hz)")
        cols = (("cps1", "CPS1 %"), ("cps2", "CPS2 %"), ("l10_mw", "L10 MW"), ("baal_minutes", "BAAL min"),
                ("baal_longest_minutes", "longest run"))
        t.add_column("area")
        for _, c in cols:
            t.add_column(c, justify="right")
        for area, e in doc["standards"].items():
            t.add_row(area, *("-" if e[k] is None else f"{e[k]:.5g}" for k, _ in cols))
        con.print(t)
        for area, e in doc["standards"].items():
            if e.get("notes"):
                con.print(f"{area}: {e['notes']}")


def cmd_simulate(args) -> int:
    def human(doc):
        _print_table(doc)
        if args.out:
            print(f"wrote {args.out}/trajectories.csv, metrics.json, response.png/.svg")

    return print_result(simulate_command(args), args.json, human)


def add_simulate_parser(sub) -> argparse.ArgumentParser:
    """simulate one controller setting and report objectives and metrics

    Simulate the closed loop for one decision vector (RK4, fixed step) and report ITAE/IAE/ITSE/ISE
    and the settling time, undershoot and overshoot of every frequency, ACE and tie-line flow.
    Without --params/--params-file the seed-paper study uses the paper's published gains (FPID:
    Tables 6+7, I: 8+9, PI: 10+11), other systems the layout's defaults.
    """
    p = command_parser(sub, "simulate", add_simulate_parser.__doc__)
    add_loop_args(p, facts="put the system's FACTS devices (IPFCs) in the loop")
    lg = p.add_mutually_exclusive_group()
    lg.add_argument("--load", choices=LOAD_CHOICES, default="step",
                    help="load scenario (default step: 0.1/0.01/0.2 pu at t = 0; random: all areas in "
                         "[-0.2, 0.2] pu; case1-3: the paper's random cases; regulation: a seeded slow drift, "
                         "fast fluctuation and random steps per area, the --config file's [regulation] "
                         "settings, docs/sampled-agc.md)")
    lg.add_argument("--load-csv", metavar="FILE",
                    help="load time series: header row, then time (s) and one column per area (pu)")
    add_load_csv_mode_arg(p)
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the random load patterns (default 0)")
    add_time_args(p)
    p.add_argument("--substeps", type=int, default=1, metavar="K",
                   help="RK4 steps per dt (default 1); 4 gives fuzzy-loop signals to ~1e-6 at 4x the cost")
    p.add_argument("--stride", "--every", dest="stride", type=int, default=None, metavar="K",
                   help="record every K-th step of dt (default: every step up to 72,000 steps, 720 s at "
                        "dt = 0.01 s; beyond, the smallest K that keeps 72,000: an hour records every 5th "
                        "step); the integration step stays dt, the trajectories (and trajectories.csv) hold "
                        "1/K of the points")
    p.add_argument("--band", metavar="BAND", default=None,
                   help="settling band: 2%% (default, of max|y|), 5%%, or abs:0.0005")
    p.add_argument("--derivative", choices=("filtered", "exact"), default=None,
                   help="derivative of ACE: PID default filtered N s/(s+N), FPID default exact")
    p.add_argument("--N", type=float, default=None, help="derivative filter bandwidth, rad/s (default 100)")
    p.add_argument("--no-saturation", action="store_true", help="FPID: do not clip the FLC inputs to [-1, 1]")
    p.add_argument("--tune-mf", action="store_true",
                   help="FPID: membership-function peaks are parameters (areaN.a_e1, a_e2, a_y), "
                        "as in 'agclab tune --tune-mf'")
    p.add_argument("--standards", action="store_true",
                   help="add NERC BAL-001 scores per area (CPS1, CPS2 with L10, BAAL minutes) from clock-minute "
                        "averages of the trajectory; needs --horizon >= 60 s (CPS2: >= 600 s and --epsilon10)")
    add_interconnection_args(p, "--standards uses")
    p.add_argument("--epsilon10", type=float, default=None, metavar="HZ",
                   help="epsilon10 of CPS2's L10, Hz (no built-in value: without it CPS2 and L10 are null)")
    add_units_arg(p)
    p.add_argument("--json", action="store_true", help="print one strict JSON object to stdout")
    p.add_argument("--out", metavar="DIR", help="write trajectories.csv, metrics.json and a figure here")
    p.set_defaults(func=cmd_simulate)
    return p
