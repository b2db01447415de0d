"""The study identity (issue 23 step 1): a hash of canonical JSON, and folders written
before it (study format agclab-study/1, a repr hash) still resume and compare.

tests/data/legacy_studies holds four folders ``agclab tune`` wrote at 0112ed4, while the
kinds were enums (its README says with which options).  Their hashes are matched by
:func:`agclab.tuning.identity.legacy_sha256` recomputed from today's objects, exactly.
"""

from __future__ import annotations

import json
import shlex
import shutil
from pathlib import Path

import pytest

import agclab as ag
from agclab.cli import build_parser, main
from agclab.cli.tune import problem_from_args
from agclab.tuning.identity import (IDENTITY_FORMAT, LEGACY_FORMAT, canonical, canonical_json,
                                    canonical_sha256, legacy_sha256)

LEGACY = Path(__file__).resolve().parent / "data" / "legacy_studies"
SMALL = "--runs 2 --pop 6 --generations 2 --horizon 5 --seed 3 --workers 1"
FOLDERS = {
    "fpid-ipfc": "--study seed-paper --controller fpid --facts",
    "pi": "--study seed-paper --controller pi",
    "pi-res-rfb": "--study seed-paper-res --controller pi --storage rfb",
    "pid-nonreheat-sampled": "--study two-area-nonreheat --controller pid --agc-period 0.1",
}


def _argv(name: str, *extra: str) -> list[str]:
    return ["tune", *shlex.split(FOLDERS[name] + " " + SMALL), *extra]


def _head(folder: Path) -> dict:
    return json.loads((folder / "study.json").read_text(encoding="utf-8"))


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("name", sorted(FOLDERS))
def test_the_legacy_hash_of_todays_objects_is_the_one_the_old_folder_holds(name):
    head = _head(LEGACY / name)
    assert head["format"] == LEGACY_FORMAT
    problem = problem_from_args(build_parser().parse_args(_argv(name)))
    ids = problem.legacy_identity()
    assert ids["system_sha256"] == head["problem"]["system_sha256"]
    assert ids["plant_sha256"] == head["problem"]["plant_sha256"]
    # the current identity is another text, so another hash
    assert problem.identity()["system_sha256"] != ids["system_sha256"]


@pytest.mark.parametrize("name", ["fpid-ipfc", "pi-res-rfb"])
def test_an_old_folder_resumes_and_is_rewritten_in_the_current_format(capsys, tmp_path, name):
    folder = tmp_path / name
    shutil.copytree(LEGACY / name, folder)
    old_runs = (folder / "runs.jsonl").read_text(encoding="utf-8")
    rc, out, err = run(capsys, *_argv(name, "--runs", "3", "--out", str(folder), "--resume", "--json"))
    assert rc == 0, err
    d = json.loads(out)
    assert d["resumed"] == 2 and len(d["runs"]) == 3
    new_runs = (folder / "runs.jsonl").read_text(encoding="utf-8")
    assert new_runs.startswith(old_runs)  # the two old runs kept as they were
    head = _head(folder)
    problem = problem_from_args(build_parser().parse_args(_argv(name)))
    assert head["format"] == IDENTITY_FORMAT
    assert {k: head["problem"][k] for k in ("system_sha256", "plant_sha256")} == problem.identity()
    # and the rewritten folder resumes as a current one
    rc, out, err = run(capsys, *_argv(name, "--runs", "3", "--out", str(folder), "--resume", "--json"))
    assert rc == 0, err
    assert json.loads(out)["resumed"] == 3


def test_an_old_folder_of_another_plant_is_refused(capsys, tmp_path):
    """The same names, options and bounds, one area's Kp changed: the legacy hash differs,
    the folder holds another study."""
    folder = tmp_path / "pi"
    shutil.copytree(LEGACY / "pi", folder)
    text = (Path(ag.__file__).parent / "data" / "seed-paper.toml").read_text(encoding="utf-8")
    assert text.count("Kp = 120.0") == 3
    cfg = tmp_path / "seed-paper.toml"
    cfg.write_text(text.replace("Kp = 120.0", "Kp = 121.0", 1), encoding="utf-8")
    argv = ["tune", "--config", str(cfg), "--controller", "pi", *shlex.split(SMALL), "--out", str(folder),
            "--resume"]
    rc, _, err = run(capsys, *argv)
    assert rc == 2 and "different study" in err and "system_sha256" in err, err
    assert _head(folder)["format"] == LEGACY_FORMAT  # left as it was


def test_an_old_folder_with_another_controller_is_refused(capsys, tmp_path):
    folder = tmp_path / "pi"
    shutil.copytree(LEGACY / "pi", folder)
    argv = _argv("pi", "--out", str(folder), "--resume")
    argv[argv.index("pi")] = "i"
    rc, _, err = run(capsys, *argv)
    assert rc == 2 and "different study" in err, err


def test_two_old_folders_compare_by_their_hashes(capsys):
    rc, out, err = run(capsys, "compare", str(LEGACY / "fpid-ipfc"), str(LEGACY / "pi"), "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert not any("differ in system" in w for w in d["warnings"])  # one plant
    assert any("controllers differ" in i for i in d["info"])
    rc, out, err = run(capsys, "compare", str(LEGACY / "pi"), str(LEGACY / "pi-res-rfb"), "--json")
    assert rc == 0, err
    assert any("differ in system" in w for w in json.loads(out)["warnings"])  # storage and sources


def test_an_old_and_a_new_folder_compare_by_system_name(capsys, tmp_path):
    new = tmp_path / "new"
    rc, _, err = run(capsys, *_argv("fpid-ipfc", "--out", str(new)))
    assert rc == 0, err
    assert _head(new)["format"] == IDENTITY_FORMAT
    rc, out, err = run(capsys, "compare", str(LEGACY / "pi"), str(new), "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert not any("differ in system" in w for w in d["warnings"])
    assert any("could not be compared by hash" in i and LEGACY_FORMAT in i for i in d["info"])
    rc, out, err = run(capsys, "compare", str(LEGACY / "pid-nonreheat-sampled"), str(new), "--json")
    assert rc == 0, err
    assert any("differ in system" in w for w in json.loads(out)["warnings"])


def test_canonical_json_is_sorted_and_names_kinds_by_the_registry():
    unit = ag.Unit(ag.Hydro, {"R": 2.0})
    c = canonical(unit)
    assert c["kind"] == {"component": "hydro"} and c["type"] == "Unit" and c["params"]["R"] == 2.0
    text = canonical_json(unit)
    assert text == json.dumps(json.loads(text), sort_keys=True, separators=(",", ":"))
    spec = ag.ControllerSpec(ag.FPID, N=50.0)
    cs = canonical(spec)
    assert cs["component"] == "fpid" and cs["values"]["N"] == 50.0 and cs["values"]["K1"] == 1.0
    assert cs["options"]["derivative"] == "exact" and cs["options"]["saturate"] is True
    # what runs decides: a default given explicitly is the same controller
    assert canonical_json(ag.ControllerSpec(ag.PID, N=100.0)) == canonical_json(ag.ControllerSpec(ag.PID))
    # floats as Python writes them, so that 0.1 + 0.2 is not 0.3
    assert canonical_sha256(0.1 + 0.2) != canonical_sha256(0.3)
    assert canonical(float("nan")) == "nan"


def test_the_identity_follows_the_plant_and_not_the_printing():
    from agclab.tuning.problem import build_problem

    seed = ag.load_builtin("seed-paper")
    i0 = build_problem(seed, ag.PI, horizon=5.0).identity()
    other = seed.replace(areas=(ag.Area("area1", Kp=121.0, units=seed.areas[0].units), *seed.areas[1:]))
    i1 = build_problem(other, ag.PI, horizon=5.0).identity()
    assert i0["plant_sha256"] != i1["plant_sha256"] and i0["system_sha256"] != i1["system_sha256"]
    # the controllers are in the loop's identity, not in the plant's
    i2 = build_problem(seed, ag.PID, horizon=5.0).identity()
    assert i2["plant_sha256"] == i0["plant_sha256"] and i2["system_sha256"] != i0["system_sha256"]
    # a name resolves to the class: the same identity
    assert build_problem(seed, ag.controller_class("pi"), horizon=5.0).identity() == i0
    # and an option of the controller is part of it
    i3 = build_problem(seed, ag.ControllerSpec(ag.PID, N=50.0), horizon=5.0).identity()
    assert i3["system_sha256"] != i2["system_sha256"]
