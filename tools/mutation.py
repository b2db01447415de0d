"""Mutation testing of agclab's numerical core with mutmut (outside CI: it is slow).

Usage (from the repository root, with mutmut installed in the environment that runs
agclab's tests, e.g. ``.venv/bin/pip install mutmut==3.8.1``)::

    python tools/mutation.py metrics            # one target
    python tools/mutation.py loads tuning       # several, one after the other
    python tools/mutation.py --list             # the targets, their files and tests
    python tools/mutation.py tuning --max-children 1
    python tools/mutation.py metrics --rev c6def51      # the tests of an older commit
    python tools/mutation.py loads --rev c6def51 --tests tests/test_cli_simulate.py

Each target mutates only its own files and runs only its fastest relevant test files
(mutmut records which tests reach each function and runs just those per mutant).  The
run happens in a scratch copy, ``build/mutation/<target>/`` (ignored by git): ``src/``,
``tests/`` and ``pyproject.toml`` are copied there and mutmut's ``[tool.mutmut]``
section is appended to the copy, so the repository's own files are never touched.  The
summary (counts per status and the score detected / (detected + undetected), detected =
killed or timed out, undetected = survived or in a function no selected test calls) is
printed and
written to ``build/mutation/<target>/summary.json``; the surviving mutants' diffs are in
``build/mutation/<target>/survivors.txt`` (``mutmut show NAME`` inside that folder
prints one).  Every run starts from a clean folder (mutmut's cache would not re-run a
survivor when only the tests changed); ``--keep`` reuses the previous run's folder.
``--rev REV`` takes ``tests/`` from git revision REV instead of the work tree (the source
under test stays the work tree's), in its own folder ``build/mutation/<target>@REV``;
``--tests`` replaces the target's test files.  mutmut's progress goes to ``mutmut.log``
in the folder.

See docs/testing.md for the scores and the explanation of every surviving mutant.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: test files whose kernel-free tests are run on the model's and the components' mutants
#: (the new files first: they are the fastest and kill most mutants)
MODEL_TESTS = ["tests/test_model_mutants.py", "tests/test_component_mutants.py", "tests/test_config_mutants.py",
               "tests/test_config_errors.py", "tests/test_ext_linear.py", "tests/test_ext_plants.py",
               "tests/test_ext_facts.py", "tests/test_user_components.py", "tests/test_mixed_controllers.py",
               "tests/test_decay.py", "tests/test_closed_form.py", "tests/test_tuning_problem.py",
               "tests/test_fuzzy_data.py", "tests/test_reference_control.py",
               "tests/test_reference_solve_ivp.py", "tests/test_golden.py"]

#: the same without the files whose kernel-free tests check no declaration (the divergence
#: criterion, the golden populations, the reference's convergence): a declaration mutant
#: runs every selected test (no per-function map), so its survivors cost the whole selection
DECLARATION_TESTS = [t for t in MODEL_TESTS if t not in (
    "tests/test_reference_control.py", "tests/test_reference_solve_ivp.py", "tests/test_golden.py",
    "tests/test_closed_form.py")]

#: the component files: the equations, derived coefficients and validation (mutmut), and
#: their class-level declarations (the declarations target)
COMPONENT_FILES = ["src/agclab/components/base.py", "src/agclab/components/area.py",
                   "src/agclab/components/tieline.py", "src/agclab/components/units/*.py",
                   "src/agclab/components/controllers/*.py", "src/agclab/components/facts/*.py",
                   "src/agclab/components/nonlinear/*.py"]

#: the catalogue controllers and Oustaloup's approximation (issue 19, item 5), and the
#: storage and source components; mutated against the kernel-free tests only, like the
#: other components (every mutant of an equation changes the generated kernel)
CATALOGUE_FILES = ["src/agclab/components/controllers/oustaloup.py", "src/agclab/components/controllers/fopid.py",
                   "src/agclab/components/controllers/tid.py", "src/agclab/components/controllers/pidn.py",
                   "src/agclab/components/controllers/fpid3.py"]
CATALOGUE_TESTS = ["tests/test_catalogue_equations.py", "tests/test_catalogue_states.py", "tests/test_catalogue_controllers.py", "tests/test_catalogue_defaults.py",
                   "tests/test_component_mutants.py", "tests/test_model_mutants.py", "tests/test_user_components.py"]
DEVICE_FILES = ["src/agclab/components/storage/*.py", "src/agclab/components/sources/*.py"]
DEVICE_TESTS = ["tests/test_device_equations.py", "tests/test_storage.py", "tests/test_renewables.py", "tests/test_catalogue_defaults.py",
                "tests/test_component_mutants.py", "tests/test_model_mutants.py", "tests/test_user_components.py"]

#: the fast tests of the benchmark statistics and the two-study comparison (no kernel, no study)
BENCHMARK_TESTS = ["tests/test_benchmark_stats.py",
                   "tests/test_benchmark_optimizers.py::test_agclabs_holm_is_the_step_down",
                   "tests/test_optimizer_protocol.py::test_holm_worked_example",
                   "tests/test_tuning_study.py::test_compare_values",
                   "tests/test_tuning_bounds.py::test_mann_whitney_at_three_runs_is_never_significant",
                   "tests/test_tuning_bounds.py::test_an_exact_test_that_cannot_reach_alpha_says_so",
                   "tests/test_verdicts.py::test_benchmark_percentiles_never_print_a_stand_in_for_infinity"]

#: the tests of pareto.py that run no study: dominance, the archive, the knee, the records
PARETO_TESTS = ["tests/test_pareto_archive.py"] + [f"tests/test_pareto.py::{t}" for t in (
    "test_non_dominated_is_the_definition", "test_non_dominated_agrees_with_pymoo_and_spans_blocks",
    "test_archive_is_the_front_of_everything_evaluated", "test_knee_is_the_farthest_point_below_the_chord_or_plane",
    "test_knee_closed_form_and_edge_cases",
    "test_a_users_multi_objective_optimiser_gets_the_archive_and_the_exact_budget")]

#: the adapters' tests that run on plain functions (no kernel), without pymoo's AGEMOEA (16 s)
ADAPTER_TESTS = (["tests/test_adapter_runs.py", "tests/test_adapter_settings.py"]
                 + [f"tests/test_adapters.py::test_every_listed_pymoo_algorithm_runs_to_the_exact_budget[{a}]"
                  for a in ("GA", "DE", "PSO", "CMAES", "ES", "SRES", "ISRES", "G3PCX", "NSGA2", "NSGA3",
                            "UNSGA3", "SMSEMOA", "SPEA2")]
                 + [f"tests/test_adapters.py::{t}" for t in (
                     "test_cma_restarts_when_it_stops_early", "test_nevergrad_sequential_optimisers_get_batches_of_one",
                     "test_unknown_names_exit_2_with_the_valid_ones")]
                 + [f"tests/test_adapters_optimise.py::{t}" for t in (
                     "test_every_pymoo_algorithm_is_in_the_single_objective_sweep",
                     "test_single_objective_optimiser_minimises_the_shifted_sphere[cma]",
                     "test_single_objective_optimiser_minimises_the_shifted_sphere[nevergrad:TwoPointsDE]",
                     "test_single_objective_optimiser_minimises_the_shifted_sphere[pymoo:GA]",
                     "test_a_run_of_seed_0_repeats[cma]", "test_a_run_of_seed_0_repeats[nevergrad:TwoPointsDE]",
                     "test_a_run_of_seed_0_repeats[pymoo:GA]",
                     "test_multi_objective_algorithm_approaches_the_bi_sphere_front[NSGA2]")])

#: the command line (issue 19, item 5): the modules of its user-facing validation, option
#: mapping and output (``agclab.cli`` itself, ``common``, ``simulate``, ``linear``, ``studies``);
#: the other subcommands' modules tune, run studies or networks per call
CLI_FILES = ["src/agclab/cli/__init__.py", "src/agclab/cli/common.py", "src/agclab/cli/simulate.py",
             "src/agclab/cli/linear.py", "src/agclab/cli/studies.py"]
#: the CLI tests that compile no new kernel and take under a second each (with the warm
#: cache, a simulate of seed-paper PI or I loads its kernels once, in mutmut's first pass,
#: and every forked mutant inherits them): the refusals (exit 2, one line naming the option,
#: before any kernel), the memory and output-folder checks, the simulate contract; not the
#: property sweeps and valid strata (3-13 s each), the --out and disk-full runs (a figure
#: each), nor the tests that start a subprocess (it would import the installed agclab, not
#: the mutant): most of the CLI's mutants reach every test through ``common.py``, so each
#: survivor costs the whole selection
CLI_TESTS = (["tests/test_cli_mutants.py"]
             + [f"tests/test_cli_sweep.py::{t}" for t in (
                 "test_simulate_invalid_stratum", "test_tune_invalid_stratum",
                 "test_tune_two_objectives_with_a_single_objective_optimiser_is_refused",
                 "test_linear_invalid_stratum", "test_studies_lists_every_built_in_file",
                 "test_study_commands_refuse_one_bad_option")]
             + [f"tests/test_hardening.py::{t}" for t in (
                 "test_absurd_step_counts_are_refused", "test_trajectories_beyond_memory_are_refused_and_stride_fits",
                 "test_stride_records_every_kth_step_of_the_full_record", "test_huge_input_files_are_refused_by_size",
                 "test_out_that_is_an_existing_file", "test_out_under_a_file_or_unwritable")]
             + [f"tests/test_cli_simulate.py::{t}" for t in (
                 "test_json_contract_paper_gains", "test_random_load_and_options", "test_load_csv", "test_table_output",
                 "test_unstable_is_a_result", "test_params_file_equals_params", "test_user_errors_exit_2",
                 "test_bad_params_file", "test_bad_config_names_file_and_field")]
             + [f"tests/test_standards_cli.py::{t}" for t in (
                 "test_contract_keys_and_values_equal_the_module", "test_every_area_frequency_has_rocof_and_nadir",
                 "test_short_horizon_cps2_null_with_a_note_and_no_epsilon10", "test_without_standards_no_block_but_rocof",
                 "test_bad_values_exit_2_with_one_line")]
             + ["tests/test_storage.py::test_command_line_storage_switch",
                "tests/test_builtin_studies.py::test_two_area_nonreheat_from_the_command_line",
                "tests/test_builtin_studies.py::test_studies_lists_every_builtin",
                "tests/test_ext_linear.py::test_linear_and_robustness_cli_through_main",
                "tests/test_ext_linear.py::test_nonlinear_configurations_are_refused"])

#: ``agclab tune`` and ``compare`` (issue 19, item 5): their option parsing and mapping to the
#: problem and the optimiser's settings, the refusals and the printing helpers
#: (``cli/tune.py``); the tests that reach its parsing and refuse or build the request
#: without tuning (no whole tuning run, no subprocess; each under a second with the warm
#: kernel cache) and ``tests/test_tune_cli_mutants.py``
CLI_TUNE_TESTS = (["tests/test_tune_cli_mutants.py"]
                  + [f"tests/test_tuning_cli.py::{t}" for t in (
                      "test_user_errors_are_one_line_and_status_2", "test_lead_cli_wires_tune")]
                  + [f"tests/test_cli_sweep.py::{t}" for t in (
                      "test_tune_invalid_stratum",
                      "test_tune_two_objectives_with_a_single_objective_optimiser_is_refused")]
                  + ["tests/test_tune_standards.py::test_too_short_exits_2_with_one_line",
                     "tests/test_adapters.py::test_unknown_names_exit_2_with_the_valid_ones",
                     "tests/test_cli_mutants.py::test_tune_and_benchmark_need_a_system",
                     "tests/test_cli_mutants.py::test_the_top_level_parser"])
#: the study commands' modules (issue 19, item 5): their shared flags and option mapping
#: (reproduce.py), the refusals before any study and the printed summaries
CLI_STUDY_FILES = ["src/agclab/cli/reproduce.py", "src/agclab/cli/catalogue.py",
                   "src/agclab/cli/standards_study.py", "src/agclab/cli/benchmark.py",
                   "src/agclab/cli/robustness.py"]
#: their fast tests: the refusals (before any kernel or study) and the parsers; the study
#: runners are stand-ins in test_study_cli_mutants.py; no whole study, no subprocess
CLI_STUDY_TESTS = (["tests/test_study_cli_mutants.py",
                    "tests/test_cli_sweep.py::test_study_commands_refuse_one_bad_option",
                    "tests/test_cli_mutants.py::test_the_top_level_parser",
                    "tests/test_cli_mutants.py::test_tune_and_benchmark_need_a_system",
                    "tests/test_catalogue_study.py::test_bad_options_exit_2_with_one_line",
                    "tests/test_catalogue_study.py::test_out_that_is_a_file",
                    "tests/test_catalogue_study.py::test_quick_budget_and_options",
                    "tests/test_standards_study.py::test_bad_options_exit_2_with_one_line",
                    "tests/test_standards_study.py::test_unfinished_study_needs_resume",
                    "tests/test_hardening.py::test_studies_beyond_memory_are_refused",
                    "tests/test_ext_robustness.py::test_cli"])

#: target -> (files to mutate, test files that exercise them)
TARGETS: dict[str, tuple[list[str], list[str]]] = {
    "metrics": (["src/agclab/metrics.py"], ["tests/test_metrics.py"]),
    "loads": (["src/agclab/loads.py"], ["tests/test_loads.py"]),
    "tuning": (["src/agclab/tuning/de.py", "src/agclab/tuning/pso.py", "src/agclab/tuning/base.py"],
               ["tests/test_tuning_optimizers.py", "tests/test_tuning_rules.py"]),
    "model": (["src/agclab/model.py", "src/agclab/config.py", "src/agclab/compiled.py"], MODEL_TESTS),
    "components": (COMPONENT_FILES, MODEL_TESTS),
    "declarations": (COMPONENT_FILES + ["src/agclab/model.py"], DECLARATION_TESTS),
    "catalogue": (CATALOGUE_FILES, CATALOGUE_TESTS),
    "devices": (DEVICE_FILES, DEVICE_TESTS),
    # issue 19, item 5: the pure-Python modules added since (their tests compile a few kernels
    # once, cached in AGCLAB_CACHE; no mutant here changes a kernel's source)
    "standards": (["src/agclab/standards.py"], ["tests/test_standards.py", "tests/test_standards_mutants.py"]),
    "regulation": (["src/agclab/regulation.py"], ["tests/test_regulation.py"]),
    # the series and the scenario (renewables.py); the loop tests of test_renewables.py
    # (closed form, robustness, tuning: 10-85 s each) do not reach this file's code beyond
    # what these do
    "renewables": (["src/agclab/renewables.py"],
                   [f"tests/test_renewables.py::{t}" for t in (
                       "test_ou_samples_follow_the_documented_recursion", "test_ou_statistics_match_the_process",
                       "test_with_sources_resamples_exactly", "test_toml_sources_schema",
                       "test_source_config_errors_name_the_field", "test_series_csv_errors",
                       # added for the first run's survivors (issue 19, item 5)
                       "test_with_sources_keeps_a_ramping_load_and_a_one_sample_series",
                       "test_ou_refusals_name_the_field", "test_ou_fields_are_stored_as_floats_and_sigma_zero_is_allowed",
                       "test_series_csv_label_and_line_numbers", "test_table_series_refusals",
                       "test_ou_seed_and_mean_refusals", "test_stored_values_and_edges")]),
    # the kernel-free tests (test_pareto.py's study tests take 10-160 s per mutant: lockstep,
    # processes, Dask, five algorithms)
    "pareto": (["src/agclab/tuning/pareto.py"], PARETO_TESTS),
    # the kernel-free tests of the statistics (test_benchmark_optimizers.py's report tests run a
    # whole benchmark, 5 optimisers x 3 runs, in a module fixture: minutes per mutant)
    "benchmark": (["src/agclab/tuning/benchmark.py", "src/agclab/tuning/compare.py"], BENCHMARK_TESTS),
    # test_adapters.py's CLI, lockstep and Dask tests tune seed-paper (minutes per mutant);
    # these minimise the sphere and check the budgets, seeds and refusals (not AGEMOEA: 16 s)
    "adapters": (["src/agclab/tuning/adapters/*.py"], ADAPTER_TESTS),
    # the argparse help texts are not mutated (see NO_MUTATE_KEYWORDS)
    "cli": (CLI_FILES, CLI_TESTS),
    # agclab tune's options (cli/tune.py; its help texts are not mutated either)
    "cli-tune": (["src/agclab/cli/tune.py"], CLI_TUNE_TESTS),
    "cli-studies": (CLI_STUDY_FILES, CLI_STUDY_TESTS),
}

#: targets whose tests are first reduced to those that need no compiled kernel and start no
#: process (see kernel_free_tests): a mutant of the equations changes the generated kernel
#: source, and recompiling it per mutant (seconds to a minute) is not affordable
KERNEL_FREE = {"model", "components", "declarations", "catalogue", "devices"}
#: targets mutated by tools/mutation_declarations.py instead of mutmut (mutmut mutates only
#: the bodies of functions and methods, not class-level declarations)
DECLARATIONS = {"declarations"}
#: extra ``[tool.mutmut]`` settings of a target: a cli-studies mutant that drops an option (a
#: refused --horizon, --alpha, ...) lets a whole study start; mutmut's default CPU limit,
#: 30 x (the tests' time + 1 s), would spend half a minute on each of those
MUTMUT_EXTRA = {"cli-studies": "timeout_multiplier = 1.0\n"}
#: targets whose copies get ``# pragma: no mutate`` on the lines of these keyword arguments
#: (argparse's ``help=``, ``description=``): mutmut makes three mutants of every string
#: literal, and a help text's would outnumber the code's; a default or a choice written on
#: the same line as a help text is then not mutated either (docs/testing.md says which)
NO_MUTATE_KEYWORDS = {"cli": ("help", "description", "workers_help"),
                      "cli-tune": ("help", "description", "workers_help"),
                      "cli-studies": ("help", "description", "workers_help", "quick_note")}


def _no_mutate_keywords(path: Path, names) -> None:
    """Append ``# pragma: no mutate`` to every line of the values of the keyword arguments
    ``names`` in ``path`` (the scratch copy; line numbers, and so mutant names, unchanged)."""
    import ast

    text = path.read_text()
    lines = text.split("\n")
    marked = set()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Call):
            for kw in node.keywords:
                if kw.arg in names:
                    marked.update(range(kw.value.lineno, kw.value.end_lineno + 1))
    for n in sorted(marked):
        if "#" not in lines[n - 1]:
            lines[n - 1] += "  # pragma: no mutate"
    path.write_text("\n".join(lines))


def _toml_list(items) -> str:
    return "[" + ", ".join(json.dumps(i) for i in items) + "]"


def prepare(target: str, rev: str | None, tests: list[str], keep: bool = False) -> Path:
    files = TARGETS[target][0]
    work = ROOT / "build" / "mutation" / (target + (f"@{rev}" if rev else ""))
    if not keep:
        shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True, exist_ok=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "golden")
    shutil.copytree(ROOT / "src", work / "src", dirs_exist_ok=True, ignore=ignore)
    if rev is None:
        shutil.copytree(ROOT / "tests", work / "tests", dirs_exist_ok=True, ignore=ignore)
    else:
        shutil.rmtree(work / "tests", ignore_errors=True)
        tar = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "tests"], capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", str(work), "--exclude", "tests/golden"], input=tar.stdout, check=True)
    # the golden files are read by test_golden.py (its kernel-free test checks them)
    if (ROOT / "tests" / "golden").is_dir() and target in KERNEL_FREE:
        shutil.copytree(ROOT / "tests" / "golden", work / "tests" / "golden", dirs_exist_ok=True)
    if target in KERNEL_FREE:
        tests = kernel_free_tests(work, tests, keep=keep)
    tests = [t for t in tests if (work / t.split("::")[0]).exists()]   # (--rev: files added since)
    if target in NO_MUTATE_KEYWORDS:
        for pattern in files:
            for f in sorted(work.glob(pattern)):
                _no_mutate_keywords(f, NO_MUTATE_KEYWORDS[target])
    extra = ["--hypothesis-seed=0"] if target in KERNEL_FREE else []   # the same examples per mutant
    text = (ROOT / "pyproject.toml").read_text()
    text = text.split("\n[tool.mutmut]\n")[0]
    text += ("\n[tool.mutmut]\n"
             f'source_paths = ["src"]\n'
             f"only_mutate = {_toml_list(files)}\n"
             f"pytest_add_cli_args_test_selection = {_toml_list(tests)}\n"
             f'pytest_add_cli_args = {_toml_list(["-p", "no:cacheprovider", "-q", *extra])}\n'
             + MUTMUT_EXTRA.get(target, ""))
    (work / "pyproject.toml").write_text(text)
    return work


#: A pytest plugin (written into the scratch copy) that makes generating a kernel module
#: or starting a process fail, and records the tests that tried: what is left runs in
#: seconds per mutant, in mutmut's own process (a subprocess would import the installed
#: agclab, not the mutant).
_KERNEL_FREE_PLUGIN = '''
import json, os, subprocess, multiprocessing.process
import pytest

_used = set()
_passed = []
_current = [None]


def _refuse(what):
    def f(*a, **k):
        _used.add(_current[0])
        raise RuntimeError(f"kernel-free selection: {what} refused")
    return f


def pytest_configure(config):
    import agclab.kernel.cache
    agclab.kernel.cache.import_source = _refuse("a generated kernel module")
    subprocess.Popen.__init__ = _refuse("a subprocess")
    multiprocessing.process.BaseProcess.start = _refuse("a process")


def pytest_runtest_logstart(nodeid, location):
    _current[0] = nodeid


def pytest_runtest_logreport(report):
    if report.when == "call" and report.passed and not hasattr(report, "wasxfail"):
        _passed.append(report.nodeid)


def pytest_sessionfinish(session, exitstatus):
    ok = [n for n in _passed if n not in _used]
    with open(os.environ["AGCLAB_KERNEL_FREE_OUT"], "w") as fh:
        json.dump(ok, fh)
'''


def kernel_free_tests(work: Path, tests: list[str], keep: bool = False) -> list[str]:
    """The tests of ``tests`` (files or node ids) that pass without compiling a kernel or
    starting a process, as node ids, in the files' order (cached in the folder)."""
    out = work / "kernel_free_tests.json"
    if keep and out.exists():
        return json.loads(out.read_text())
    present = [t for t in tests if (work / t.split("::")[0]).exists()]
    (work / "_kernel_free.py").write_text(_KERNEL_FREE_PLUGIN)
    env = _env("model")
    env["PYTHONPATH"] = os.pathsep.join([str(work / "src"), str(work)])
    env["AGCLAB_KERNEL_FREE_OUT"] = str(out)
    with (work / "kernel_free.log").open("w") as log:
        subprocess.run([sys.executable, "-m", "pytest", "--rootdir=.", "-p", "_kernel_free", "-p", "no:cacheprovider", "-q",
                        "--hypothesis-seed=0", *present], cwd=work, env=env, stdout=log, stderr=subprocess.STDOUT)
    ids = json.loads(out.read_text())
    print(f"   {len(ids)} kernel-free tests in {len(present)} files (list: {out})", flush=True)
    return ids


def summarise(work: Path, target: str, tests: list[str], rev: str | None, show: bool = True) -> dict:
    env = _env()
    decl = None
    if target in DECLARATIONS:
        decl = json.loads((work / "declarations.json").read_text())
        status = decl["status"]
    else:
        res = subprocess.run([sys.executable, "-m", "mutmut", "results", "--all", "true"], cwd=work,
                             capture_output=True, text=True, env=env, check=True)
        status = {}
        for line in res.stdout.splitlines():
            name, sep, st = line.strip().rpartition(": ")
            if sep and name:
                status[name] = st
    counts = Counter(status.values())
    per_module = {}
    for name, st in status.items():
        # agclab.tuning.de.x_mutation__mutmut_3, agclab.model.xǁAreaǁ__post_init____mutmut_2,
        # agclab.components.units.gas.Gas.X__decl_2
        mod = re.split(r"\.x_|\.x\u01c1|\.[A-Z_][A-Za-z0-9_]*\.[A-Za-z0-9_]+__decl_|\.[A-Za-z0-9_]+__decl_",
                       name)[0]
        per_module.setdefault(mod, Counter())[st] += 1
    import tomllib

    tests = tomllib.loads((work / "pyproject.toml").read_text())["tool"]["mutmut"][
        "pytest_add_cli_args_test_selection"]                  # what the run really used
    summary = {"target": target, "files": TARGETS[target][0], "tests": tests, "tests_rev": rev,
               "counts": dict(sorted(counts.items())), "total": len(status),
               "score": _score(counts),
               "per_module": {m: {"counts": dict(sorted(c.items())), "score": _score(c)}
                              for m, c in sorted(per_module.items())},
               "survivors": sorted(n for n, s in status.items() if s == "survived")}
    (work / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if not show:
        return summary
    with (work / "survivors.txt").open("w") as fh:
        for n in summary["survivors"]:
            if decl is not None:
                fh.write(f"# {n}\n{decl['diffs'][n]}\n")
                continue
            shown = subprocess.run([sys.executable, "-m", "mutmut", "show", n], cwd=work,
                                   capture_output=True, text=True, env=env)
            fh.write(f"# {n}\n{shown.stdout}\n")
    return summary


def _score(counts) -> float | None:
    """detected / (detected + undetected); a mutant that makes the tests time out (an
    endless loop) was detected too, one in a function no selected test calls ("no tests")
    was not."""
    det = counts.get("killed", 0) + counts.get("timeout", 0)
    surv = counts.get("survived", 0) + counts.get("no tests", 0)
    return round(det / (det + surv), 4) if det + surv else None


def _env(target: str | None = None) -> dict:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)          # the scratch copy's src/ must be the code under test
    env.setdefault("NUMBA_NUM_THREADS", "1")
    if target in KERNEL_FREE:
        # nothing a mutant generates reaches the user's kernel cache
        env["AGCLAB_CACHE"] = str(ROOT / "build" / "mutation" / "kernel-cache")
    return env


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("targets", nargs="*", choices=[*TARGETS, []], metavar="TARGET",
                    help=f"one or more of: {', '.join(TARGETS)}")
    ap.add_argument("--list", action="store_true", help="print the targets and exit")
    ap.add_argument("--max-children", type=int, default=2, help="parallel mutant runs (default 2)")
    ap.add_argument("--rev", help="take tests/ from this git revision (e.g. the score before a change)")
    ap.add_argument("--tests", nargs="+", metavar="FILE", help="test files to run instead of the target's")
    ap.add_argument("--keep", action="store_true", help="reuse the previous run's folder and mutmut cache")
    ap.add_argument("--summary-only", action="store_true",
                    help="recompute summary.json and survivors.txt of an existing run, without running")
    args = ap.parse_args(argv)
    if args.list or not args.targets:
        for t, (files, tests) in TARGETS.items():
            print(f"{t}: mutates {', '.join(files)}; runs {', '.join(tests)}")
        return 0
    for target in args.targets:
        tests = args.tests or TARGETS[target][1]
        if args.summary_only:
            work = ROOT / "build" / "mutation" / (target + (f"@{args.rev}" if args.rev else ""))
            s = summarise(work, target, tests, args.rev, show=False)
            print(json.dumps({k: (v if k != "tests" else f"{len(v)} tests") for k, v in s.items() if k != "survivors"}, indent=2))
            continue
        work = prepare(target, args.rev, tests, keep=args.keep)
        if target in DECLARATIONS:
            print(f"== {target}: declaration mutants in {work} (log: declarations.log)", flush=True)
            rc = subprocess.run([sys.executable, str(Path(__file__).with_name("mutation_declarations.py")),
                                 str(work), *TARGETS[target][0]], env=_env(target)).returncode
        else:
            print(f"== {target}: mutmut in {work} (log: mutmut.log)", flush=True)
            with (work / "mutmut.log").open("w") as log:
                rc = subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", str(args.max_children)],
                                    cwd=work, env=_env(target), stdout=log, stderr=subprocess.STDOUT).returncode
        if rc != 0:
            print(f"mutmut run failed for {target} (exit {rc}); see {work / 'mutmut.log'}", file=sys.stderr)
            return rc
        s = summarise(work, target, tests, args.rev)
        print(json.dumps({k: (v if k != "tests" else f"{len(v)} tests") for k, v in s.items() if k != "survivors"}, indent=2))
        print(f"{len(s['survivors'])} survivors: {work / 'survivors.txt'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
