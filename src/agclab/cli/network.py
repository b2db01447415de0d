"""``agclab network``: a controller tuned on the reduced model, run as the AGC of an ANDES network.

Needs ANDES (``pip install 'agclab[network]'``); without it the command exits 2 with one
line saying so.  See docs/network.md.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

from ..errors import NetworkError, OptionError
from .common import add_controller_arg, add_params_args, display_label, finite_or_none
from .common import command_parser, print_result, public

__all__ = ["add_network_parser", "network_command", "cmd_network", "parse_step"]


def parse_step(text: str | None, at: float):
    """``PQ_0:0.5`` -> :class:`~agclab.network.agc.LoadStep` (pu of the system base)."""
    from ..network.agc import LoadStep

    name, colon, val = (text or "").rpartition(":")
    try:
        dp = float(val)
    except ValueError:
        dp = float("nan")
    if not (colon and name and math.isfinite(dp)):
        raise NetworkError(f"--step {text!r}: expected PQ_IDX:DP, a PQ load of the case and a step in pu of the "
                           "system base (100 MVA), e.g. --step PQ_0:0.5")
    if not (math.isfinite(at) and at >= 0):
        raise OptionError(f"--at {at!r}: need a time >= 0 s")
    return LoadStep(name, dp, at)


def _default_pq(ss) -> str:
    return str(ss.PQ.idx.v[0])


def network_command(args) -> dict[str, Any]:
    """Run ``agclab network``; return the JSON document (also used by tests)."""
    from ..network import require_andes

    for flag, v in (("--horizon", args.horizon), ("--agc-period", args.agc_period)):
        if not (math.isfinite(v) and v > 0):
            raise OptionError(f"{flag} {v!r}: need a positive number of seconds")
    ranked = _check_rank_args(args)
    if args.out:
        from .._io import check_out_dir

        check_out_dir(args.out)
    require_andes()
    from ..network.case import export_toml, open_case, reduce_case

    t_start = time.perf_counter()
    ss = open_case(args.case)
    rm = reduce_case(ss, args.case, _tie_model(args))
    step = parse_step(args.step or f"{_default_pq(ss)}:0.5", args.at)
    from ..network.agc import load_step_area

    _, step_area = load_step_area(ss, rm, step)
    doc: dict[str, Any] = {"case": args.case, "tie_model": rm.tie_model}
    if args.export_toml:
        from .._io import atomic_write_text

        atomic_write_text(Path(args.export_toml),
                          export_toml(rm, step_area, step.dP * rm.Sb / rm.Pr[step_area],
                                      agc_period=_reduced_agc_period(args)) + "\n")
        doc["exported"] = str(args.export_toml)
    doc["reduced_model"] = {
        a.name: {"andes_area": rm.area_names[i], "Pr_mw": a.Pr, "H_s": rm.H[i], "D_pu_per_hz": rm.D[i],
                 "D_case_pu_per_hz": rm.D_case[i], "Kp": a.Kp, "Tp": a.Tp, "B": a.B,
                 "units": [dict(u.params, participation=u.participation) for u in a.units]}
        for i, a in enumerate(rm.system.areas)}
    doc["lines"] = [{"from": rm.system.areas[ln.a].name, "to": rm.system.areas[ln.b].name, "T": ln.T,
                     "T_sys_pu_per_rad": c.T_sys, "P0_mw": c.P0 * rm.Sb, "andes_lines": [str(ss.Line.idx.v[k])
                                                                                           for k in c.lines],
                     # T_sys_pu_per_rad stays the corridor's P-delta (the key's meaning before --tie-model)
                     "tie_model": rm.tie_model, "T_corridor": c.T_sys * rm.Sb / rm.Pr[c.a],
                     "T_machines": finite_or_none(c.T_sys_machines * rm.Sb / rm.Pr[c.a]),
                     "T_sys_machines_pu_per_rad": finite_or_none(c.T_sys_machines)}
                    for ln, c in zip(rm.system.lines, rm.corridors)]
    doc["notes"] = list(rm.notes)
    if getattr(args, "rank", None) is not None:
        doc.update(_rank(args, rm, step, step_area, t_start, ranked))
        return doc
    if args.controller is None:
        if not args.export_toml:
            raise OptionError("give --controller KIND (run the AGC on both models), --rank KIND,KIND,... "
                              "(rank several on both) or --export-toml FILE")
        return doc
    from ..compiled import compile_system
    from .common import controllers_from_args, params_from_args

    spec = controllers_from_args(args, rm.system)
    cs = compile_system(rm.system, spec)
    if args.params_file and Path(args.params_file).is_dir():  # a tune output folder
        args.params_file = str(Path(args.params_file) / "best.json")
    x = params_from_args(args, cs.layout, rm.system, spec.name, False)
    del ss  # run_network opens its own copy of the case (a fresh power flow)
    one, red, net, nr = _run_one(args, rm, spec, cs, x, step, step_area)
    names = [a.name for a in rm.system.areas]
    doc.update({
        "controller": spec.name,
        "params": one["params"],
        "step": _step_doc(step, rm, names, step_area),
        "horizon": args.horizon,
        "agc_period": args.agc_period,
        "reduced_agc_period": one["reduced_agc_period"],
        "reduced": one["reduced"],
        "network": one["network"],
        "oscillation_hz": one["oscillation_hz"],
        "linear_tie_mode": one["linear_tie_mode"],
        "closed_form_df_hz": rm.closed_form_df(step.dP),
        "network_losses_change_mw": one["network_losses_change_mw"],
        "timing_s": {"andes_setup": nr.setup_s, "andes_tds": nr.tds_s, "reduced": one["timing_s"]["reduced"],
                     "total": time.perf_counter() - t_start},
    })
    if args.out:
        _write_out(Path(args.out), doc, red, net, names)
    doc["_trajectories"] = {"reduced": red, "network": net}
    return doc


def _step_doc(step, rm, names, step_area) -> dict[str, Any]:
    return {"pq": step.pq, "dP_pu_sb": step.dP, "dP_mw": step.dP * rm.Sb, "at_s": step.at,
            "area": names[step_area]}


def _tie_model(args) -> str:
    from ..network.case import DEFAULT_TIE_MODEL

    return getattr(args, "tie_model", None) or DEFAULT_TIE_MODEL


def _reduced_agc_period(args) -> float:
    """The reduced model's AGC cycle: the network's (``--reduced-agc sampled``, the default) or 0
    (``--reduced-agc continuous``)."""
    return 0.0 if getattr(args, "reduced_agc", None) == "continuous" else float(args.agc_period)


def _reduced_cs(args, rm, spec, cs):
    """The reduced loop that is simulated: ``cs`` itself (continuous) or recompiled with the
    network's sampled AGC cycle."""
    ts = _reduced_agc_period(args)
    if ts <= 0:
        return cs
    from ..compiled import compile_system

    return compile_system(rm.system.replace(agc_period=ts), spec)


def _run_one(args, rm, spec, cs, x, step, step_area):
    """One controller on both models: (its entry of the document, the reduced model's and the
    network's trajectories, the NetworkRun).  Raises NetworkError when ANDES's TDS fails.
    ``cs`` is the continuous reduced loop (its linear tie mode); the simulated one has the
    network's AGC cycle unless ``--reduced-agc continuous``."""
    from ..components.controllers.none import NoControl
    from ..network.agc import metrics, oscillation_hz, run_network, run_reduced, tie_mode

    control = spec.kind is not NoControl
    names = [a.name for a in rm.system.areas]
    t_red = time.perf_counter()
    red = run_reduced(_reduced_cs(args, rm, spec, cs), x, rm, step, step_area, args.horizon)
    t_red = time.perf_counter() - t_red
    nr = run_network(args.case, cs, x, step, horizon=args.horizon, agc_period=args.agc_period, control=control)
    net = nr.traj
    one = {"params": cs.layout.as_dict(x),
           "reduced": {n: m.as_dict() for n, m in zip(names, metrics(red, step.at))},
           "network": {n: m.as_dict() for n, m in zip(names, metrics(net, step.at))},
           "oscillation_hz": {"reduced": finite_or_none(oscillation_hz(red, step.at)),
                              "network": finite_or_none(oscillation_hz(net, step.at))},
           "linear_tie_mode": tie_mode(cs, x),
           "reduced_agc_period": _reduced_agc_period(args),
           "network_losses_change_mw": finite_or_none(nr.losses_change),
           "timing_s": {"andes_setup": nr.setup_s, "andes_tds": nr.tds_s, "reduced": t_red}}
    return one, red, net, nr


# --------------------------------------------------------------------------- --rank


def parse_rank(text: str | None, rank_params) -> tuple[list[tuple[str, Any]], dict[str, str]]:
    """``--rank i,pi,pid`` and ``--rank-params NAME=FILE_OR_TUNE_DIR ...`` -> ([(name, spec)],
    {name: params file}); checked before any ANDES work (OptionError, one line)."""
    from ..controllers import controller_spec
    from ..errors import AgclabError

    items = [t.strip() for t in (text or "").split(",")]
    if not text or any(not t for t in items):
        raise OptionError(f"--rank {text!r}: expected two or more controllers separated by commas, "
                          "e.g. --rank i,pi,pid (no empty entries)")
    out: list[tuple[str, Any]] = []
    for t in items:
        try:
            spec = controller_spec(t)
        except AgclabError as e:
            raise OptionError(f"--rank {text}: {e}") from None
        name = getattr(spec, "label", None) or spec.name
        if name in [n for n, _ in out]:
            raise OptionError(f"--rank {text}: {t!r} is given twice; name each controller once")
        out.append((name, spec))
    if len(out) < 2:
        raise OptionError(f"--rank {text}: one controller; rank two or more (run one with --controller "
                          f"{items[0]})")
    files: dict[str, str] = {}
    given = {t.lower(): n for t, (n, _) in zip(items, out)}
    for item in rank_params or ():
        key, eq, path = item.partition("=")
        key = key.strip()
        if not (eq and key and path):
            raise OptionError(f"--rank-params {item!r}: expected NAME=FILE.json or NAME=TUNE_DIR, "
                              "e.g. --rank-params pid=out/tune_pid")
        name = given.get(key.lower(), key if key in given.values() else None)
        if name is None:
            raise OptionError(f"--rank-params {item}: {key!r} is not one of --rank's controllers "
                              f"({', '.join(n for n, _ in out)})")
        if name in files:
            raise OptionError(f"--rank-params {item}: {name!r} has parameters already ({files[name]})")
        p = Path(path)
        if p.is_dir():  # a tune output folder
            p = p / "best.json"
        if not p.is_file():
            raise OptionError(f"--rank-params {item}: no such file {str(p)!r}; give a JSON file of named "
                              "parameters or a tune output folder (with best.json)")
        files[name] = str(p)
    return out, files


def _check_rank_args(args):
    """The --rank options' consistency with the single-controller ones; the parsed list."""
    if getattr(args, "rank", None) is None:
        if getattr(args, "rank_params", None):
            raise OptionError("--rank-params needs --rank KIND,KIND,... (for one controller use --params or "
                              "--params-file)")
        return None
    for flag, v in (("--controller", args.controller), ("--params", args.params),
                    ("--params-file", args.params_file)):
        if v is not None:
            raise OptionError(f"--rank and {flag} do not go together: --rank runs every controller it names, "
                              "each with its defaults or --rank-params NAME=FILE_OR_TUNE_DIR")
    return parse_rank(args.rank, getattr(args, "rank_params", None))


def _diverged(tr) -> bool:
    """The simulator's own divergence criterion (agclab.simulate.DF_LIMIT): a non-finite sample,
    or some |df| beyond 5 Hz."""
    import numpy as np

    from ..simulate import DF_LIMIT

    arrs = (tr.df, tr.ace, tr.ptie, tr.u)
    return not all(np.isfinite(a).all() for a in arrs) or bool(np.nanmax(np.abs(tr.df), initial=0.0) > DF_LIMIT)


def _itae_sum(per_area: dict) -> float | None:
    vals = [m["itae"] for m in per_area.values()]
    return None if any(v is None for v in vals) else float(sum(vals))


def _rank(args, rm, step, step_area, t_start, ranked) -> dict[str, Any]:
    """Run every controller of --rank on both models; the document's ranking part."""
    import argparse as _ap

    from ..compiled import compile_system
    from ..errors import NetworkError as _NE
    from ..network.rank import rank_controllers
    from ..verdict import eigen_verdicts, is_linear
    from .common import params_from_args

    specs, files = ranked
    names = [a.name for a in rm.system.areas]
    entries: dict[str, Any] = {}
    trajs: dict[str, Any] = {}
    for name, spec in specs:
        cs = compile_system(rm.system, spec)
        src = files.get(name)
        pa = _ap.Namespace(params=None, params_file=src)
        x = params_from_args(pa, cs, rm.system, spec.name, False)
        entry: dict[str, Any] = {"controller": spec.name, "params_source": src or "defaults"}
        try:
            one, red, net, nr = _run_one(args, rm, spec, cs, x, step, step_area)
            status_net, reason = ("diverged" if _diverged(net) else "ok"), None
        except _NE as e:  # ANDES's TDS stopped (a controller driving the network away)
            from ..network.agc import metrics, run_reduced

            from ..network.agc import tie_mode

            t_red = time.perf_counter()
            red = run_reduced(_reduced_cs(args, rm, spec, cs), x, rm, step, step_area, args.horizon)
            net, reason = None, str(e)
            none = {k: None for k in ("df_final", "df_nadir", "t_nadir", "itae", "ace_final")}
            one = {"params": cs.layout.as_dict(x),
                   "reduced": {n: m.as_dict() for n, m in zip(names, metrics(red, step.at))},
                   "network": {n: dict(none) for n in names},
                   "oscillation_hz": {"reduced": None, "network": None}, "network_losses_change_mw": None,
                   "linear_tie_mode": tie_mode(cs, x), "reduced_agc_period": _reduced_agc_period(args),
                   "timing_s": {"andes_setup": None, "andes_tds": None, "reduced": time.perf_counter() - t_red}}
            status_net = "failed"
        status_red = "diverged" if _diverged(red) else "ok"
        entry.update(one)
        entry["status"] = {"reduced": status_red, "network": status_net}
        if reason:
            entry["network_failure"] = reason
        entry["itae_sum"] = {"reduced": _itae_sum(one["reduced"]) if status_red == "ok" else None,
                             "network": _itae_sum(one["network"]) if status_net == "ok" else None}
        # the reduced model's loop verdict from its eigenvalues (linear loops only: cheap)
        entry["reduced_verdict"] = eigen_verdicts(cs, x[None, :])[0].as_dict() if is_linear(cs) else None
        entries[name] = entry
        trajs[name] = {"reduced": red, "network": net}
    order = [n for n, _ in specs]
    ranking = rank_controllers(order, {n: entries[n]["itae_sum"]["reduced"] for n in order},
                               {n: entries[n]["itae_sum"]["network"] for n in order})
    part = {"step": _step_doc(step, rm, names, step_area), "horizon": args.horizon, "agc_period": args.agc_period,
            "reduced_agc_period": _reduced_agc_period(args),
            "closed_form_df_hz": rm.closed_form_df(step.dP), "ranking": ranking, "controllers": entries,
            "timing_s": {"total": time.perf_counter() - t_start}}
    if args.out:
        _write_rank_out(Path(args.out), dict(part, case=args.case), trajs, names)
    part["_trajectories"] = trajs
    return part


def _safe(name: str) -> str:
    import re

    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "controller"


def _write_rank_out(out: Path, doc, trajs, names) -> None:
    from .._io import atomic_write_text, make_out_dir

    make_out_dir(out)
    for ctrl, tr in trajs.items():
        for model in ("reduced", "network"):
            if tr[model] is not None:
                _csv(out / f"{_safe(ctrl)}_{model}.csv", tr[model], names)
    atomic_write_text(out / "network.json", json.dumps(public(doc), indent=2, allow_nan=False) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for i, n in enumerate(names):
        fig, axs = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        for ax, model in zip(axs, ("reduced", "network")):
            for k, (ctrl, tr) in enumerate(trajs.items()):  # one colour per controller on both panels
                if tr[model] is not None and not _diverged(tr[model]):
                    ax.plot(tr[model].t, tr[model].ace[:, i], color=f"C{k % 10}", label=display_label(ctrl))
            ax.set_ylabel(f"ACE (pu), {model}")
            ax.grid(True, alpha=0.3)
        for ax in axs:
            if ax.lines:
                ax.legend()
        axs[0].set_title(f"{doc['case']}: {n}, ACE per controller (AGC every {doc['agc_period']:g} s on the network)")
        axs[-1].set_xlabel("t (s)")
        _save_png(fig, out / f"{n}_ace.png")
    atomic_write_text(out / "report.md", rank_markdown(doc))


def _fmt_fom(entry, model) -> str:
    st = entry["status"][model]
    v = entry["itae_sum"][model]
    return st if st != "ok" or v is None else f"{v:.5g}"


def rank_markdown(doc) -> str:
    """The ranking's report: a table of the controllers on both models and the verdict."""
    st, rk = doc["step"], doc["ranking"]
    lines = [f"# Network check: {doc['case']}, ranking {', '.join(display_label(n) for n in doc['controllers'])}",
             "", f"Load step {st['dP_mw']:g} MW at {st['pq']} ({st['area']}) at t = {st['at_s']:g} s; horizon "
             f"{doc['horizon']:g} s; AGC cycle {doc['agc_period']:g} s on the network, {_red_agc(doc)} on the "
             f"reduced model; tie model {doc.get('tie_model', '-')}.", "", f"Figure of merit: {rk['criterion']}.", "",
             "| controller | parameters | ITAE reduced | rank | ITAE network | rank | reduced loop (eigenvalues) |",
             "|---|---|---|---|---|---|---|"]
    for n, e in doc["controllers"].items():
        v = e.get("reduced_verdict")
        ver = "-" if v is None else (v["verdict"] + ("" if v["spectral_abscissa"] is None else
                                                     f", max Re = {v['spectral_abscissa']:.3g} 1/s"))
        lines.append(f"| {display_label(n)} | {e['params_source']} | {_fmt_fom(e, 'reduced')} | "
                     f"{rk['ranks']['reduced'][n]} | {_fmt_fom(e, 'network')} | {rk['ranks']['network'][n]} | "
                     f"{ver} |")
    tau = "-" if rk["kendall_tau"] is None else f"{rk['kendall_tau']:.3g}"
    lines += ["", f"Order, best first: reduced {' < '.join(map(display_label, rk['reduced']))}; network "
                  f"{' < '.join(map(display_label, rk['network']))}.", "",
              f"Kendall's tau-b = {tau}; the reduced model's ranking: **{rk['verdict']}** "
              f"(criterion: {rk['holds_criterion']}).",
              ""]
    fails = [f"* {display_label(n)}: {e['network_failure']}" for n, e in doc["controllers"].items()
             if e.get("network_failure")]
    if fails:
        lines += ["ANDES's simulation failed:", ""] + fails + [""]
    lines += [f"Timing: total {doc['timing_s']['total']:.1f} s.", ""]
    return "\n".join(lines)


def _csv(path: Path, tr, names) -> None:
    import csv

    from .._io import atomic_file

    with atomic_file(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t"] + [f"{s}_{n}" for n in names for s in ("df", "ace", "ptie", "u")])
        for k in range(tr.t.size):
            row = [f"{tr.t[k]:.6g}"]
            for i in range(len(names)):
                row += [f"{v:.10g}" for v in (tr.df[k, i], tr.ace[k, i], tr.ptie[k, i], tr.u[k, i])]
            w.writerow(row)


def _write_out(out: Path, doc, red, net, names) -> None:
    from .._io import atomic_write_text, make_out_dir

    make_out_dir(out)
    _csv(out / "reduced.csv", red, names)
    _csv(out / "network.csv", net, names)
    atomic_write_text(out / "network.json", json.dumps(public(doc), indent=2, allow_nan=False) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for i, n in enumerate(names):
        fig, axs = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
        for ax, attr, lab in zip(axs, ("df", "ace", "ptie"), ("df (Hz)", "ACE (pu)", "dPtie (pu)")):
            ax.plot(red.t, getattr(red, attr)[:, i], label="reduced model")
            ax.plot(net.t, getattr(net, attr)[:, i], label="ANDES network", linestyle="--")
            ax.set_ylabel(lab)
            ax.grid(True, alpha=0.3)
        axs[0].legend()
        axs[0].set_title(f"{doc['case']}: {n} ({doc['controller']}, AGC every {doc['agc_period']:g} s)")
        axs[-1].set_xlabel("t (s)")
        _save_png(fig, out / f"{n}.png")
    atomic_write_text(out / "report.md", report_markdown(doc))


def _save_png(fig, path: Path) -> None:
    """Write ``fig`` to ``path`` (atomically) and close it."""
    import matplotlib.pyplot as plt

    from .._io import atomic_path

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=110)
    finally:
        plt.close(fig)


def _red_agc(doc) -> str:
    ts = doc.get("reduced_agc_period")
    return "continuous" if not ts else f"every {ts:g} s"


def report_markdown(doc) -> str:
    """A short report of one ``agclab network`` run."""
    st = doc["step"]
    lines = [f"# Network check: {doc['case']}, controller {doc['controller']}", "",
             f"Load step {st['dP_mw']:g} MW at {st['pq']} ({st['area']}) at t = {st['at_s']:g} s; "
             f"horizon {doc['horizon']:g} s; AGC cycle {doc['agc_period']:g} s on the network, {_red_agc(doc)} on "
             f"the reduced model; tie model {doc.get('tie_model', '-')}.", "",
             "| area | model | df_final (Hz) | df_nadir (Hz) | t_nadir (s) | ITAE (pu s^2) | ACE_final (pu) |",
             "|---|---|---|---|---|---|---|"]
    for area in doc["reduced"]:
        for model in ("reduced", "network"):
            m = doc[model][area]
            lines.append(f"| {area} | {model} | " + " | ".join("-" if m[k] is None else f"{m[k]:.5g}" for k in
                                                            ("df_final", "df_nadir", "t_nadir", "itae",
                                                             "ace_final")) + " |")
    o = doc["oscillation_hz"]
    fmt = (lambda v: "-" if v is None else f"{v:.3g} Hz")
    lm = doc.get("linear_tie_mode")
    lines += ["", f"Inter-area oscillation (zero crossings of df1 - df2 over 10 s after the step): reduced "
                  f"{fmt(o['reduced'])}, network {fmt(o['network'])}; the continuous reduced loop's tie mode "
                  f"(eigenvalues): {'-' if lm is None else fmt(lm['frequency_hz'])}.", "",
              f"Closed form without AGC, lossless: df = {doc['closed_form_df_hz']:.5g} Hz; the network's losses "
              f"changed by {doc['network_losses_change_mw']:.3g} MW.", "",
              "Notes on the reduced model:", ""] + [f"* {n}" for n in doc["notes"]] + [
              "", f"Timing: ANDES setup {doc['timing_s']['andes_setup']:.1f} s, TDS with AGC "
                  f"{doc['timing_s']['andes_tds']:.1f} s, total {doc['timing_s']['total']:.1f} s.", ""]
    return "\n".join(lines)


def cmd_network(args) -> int:
    def human(doc):
        if "ranking" in doc:
            print(rank_markdown(doc))
        elif "reduced" in doc:
            print(report_markdown(doc))
        if doc.get("exported"):
            print(f"wrote {doc['exported']}")
        if args.out:
            what = ("<controller>_reduced.csv, <controller>_network.csv, network.json, <area>_ace.png, report.md"
                    if "ranking" in doc else "reduced.csv, network.csv, network.json, <area>.png, report.md")
            print(f"wrote {args.out}/{what}")

    return print_result(network_command(args), args.json, human)


def add_network_parser(sub) -> argparse.ArgumentParser:
    """run a controller as the AGC of an ANDES network beside agclab's reduced model

    Derive agclab's reduced model of an ANDES case (one area per ANDES Area: inertia, damping,
    droops, TGOV1 reheat stages, the corridor's synchronising coefficient), optionally write it as
    TOML, and run a controller as the sampled AGC of ANDES's time-domain simulation and on the
    reduced model, side by side. Needs ANDES: pip install 'agclab[network]'.
    """
    p = command_parser(sub, "network", add_network_parser.__doc__)
    p.add_argument("--case", default="kundur", metavar="NAME|FILE",
                   help="kundur (default), ieee39, or an ANDES case file with an Area model")
    add_controller_arg(p, "the AGC of every area")
    add_params_args(p)
    p.add_argument("--rank", metavar="KIND,KIND,...", default=None,
                   help="rank several controllers (two or more, e.g. i,pi,pid,fpid) on both models by the ITAE "
                        "summed over the areas, and say whether the reduced model's order holds on the network "
                        "(instead of --controller)")
    p.add_argument("--rank-params", metavar="NAME=FILE", action="append", default=None,
                   help="the parameters of one of --rank's controllers: a JSON file of named parameters or a "
                        "tune output folder (its best.json); repeatable; a controller without one runs with "
                        "its defaults")
    p.add_argument("--step", metavar="PQ:DP", default=None,
                   help="load step at a PQ load, pu of the 100 MVA system base (default: the case's first PQ, 0.5)")
    p.add_argument("--at", type=float, default=1.0, metavar="SECONDS", help="time of the load step (default 1 s)")
    p.add_argument("--horizon", type=float, default=60.0, metavar="SECONDS", help="simulated time (default 60 s)")
    p.add_argument("--agc-period", type=float, default=2.0, metavar="SECONDS",
                   help="AGC cycle on the network (default 2 s)")
    p.add_argument("--tie-model", choices=("machines", "corridor"), default=None,
                   help="the tie-line's synchronising coefficient: machines (default; the network Kron-reduced to "
                        "the machines' EMFs behind x'd, aggregated between the areas' centres of inertia) or "
                        "corridor (the corridor's own P-delta at the boundary buses, as before)")
    p.add_argument("--reduced-agc", choices=("sampled", "continuous"), default="sampled",
                   help="the reduced model's AGC: sampled every --agc-period like the network's (default) or "
                        "continuous")
    p.add_argument("--export-toml", metavar="FILE", help="write the reduced model as agclab TOML (--config FILE)")
    p.add_argument("--json", action="store_true", help="print one strict JSON object to stdout")
    p.add_argument("--out", metavar="DIR", help="write both trajectories (CSV), a plot per area and report.md")
    return p
