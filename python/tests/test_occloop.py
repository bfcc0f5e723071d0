"""The occloop Python module against the CLI it mirrors (ctest label python).

ctest sets PYTHONPATH to build/python, OCCLOOP_CLI to the built occloop binary
and SUMO_HOME. The smoke suite runs once per session into a shared folder
(module and CLI side by side, one generated-network cache beside them).
"""
import json
import os
import pathlib
import subprocess

import numpy
import pytest

import occloop

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = os.environ.get("OCCLOOP_CLI", str(ROOT / "build" / "apps" / "occloop"))
SMOKE = str(ROOT / "scenarios" / "suites" / "smoke.yaml")
BASELINES = ROOT / "tests" / "data" / "baselines" / "smoke"


@pytest.fixture(scope="session")
def runs(tmp_path_factory):
    """The smoke suite with idm+gate, -j 1: from Python (its return value) and from the CLI."""
    base = tmp_path_factory.mktemp("smoke")
    py_out = base / "python"
    cli_out = base / "cli"
    summary = occloop.run(SMOKE, planner="idm+gate", jobs=1, out=str(py_out), log_level="warn")
    subprocess.run([CLI, "--log-level", "warn", "run", SMOKE, "--planner", "idm+gate", "-j", "1",
                    "--out", str(cli_out)], check=True, stdout=subprocess.DEVNULL)
    return summary, py_out, cli_out


def test_run_returns_the_summary_it_wrote(runs):
    summary, py_out, _ = runs
    with open(py_out / "summary.json") as f:
        assert summary == json.load(f)
    assert summary["planner"] == "idm+gate"
    assert summary["runs_ok"] == 3 and summary["runs_failed"] == 0
    assert (py_out / "summary.csv").is_file() and (py_out / "run.yaml").is_file()


def test_run_equals_the_cli_run(runs):
    summary, py_out, cli_out = runs
    assert (py_out / "summary.json").read_bytes() == (cli_out / "summary.json").read_bytes()
    assert (py_out / "summary.csv").read_bytes() == (cli_out / "summary.csv").read_bytes()
    with open(cli_out / "summary.json") as f:
        assert summary == json.load(f)


def cli_check(baseline, candidate, metrics, report):
    args = [CLI, "check", "--baseline", baseline, "--candidate", candidate, "--report", report]
    for m in metrics:
        args += ["--metric", m]
    return subprocess.run(args, capture_output=True, text=True)


@pytest.mark.parametrize("baseline,exit_code", [("idm", 0), ("expert", 1)])
def test_check_as_the_cli(tmp_path, baseline, exit_code):
    base = str(BASELINES / baseline / "summary.json")
    # The smoke summary of models/preworld-small/epoch1.ckpt (the shipped baseline until 2026-12-22): driving score
    # 0.194 [0.151, 0.232], collision rate 0.667, against idm's 0.206 and the expert's 0.282, both collision-free.
    cand = str(ROOT / "tests" / "data" / "check" / "smoke-epoch1-summary.json")
    metrics = ["driving_score", "collision_rate"]
    r = occloop.check(base, cand, tolerance=0.02, metric=metrics, report=str(tmp_path / "py"))
    cli = cli_check(base, cand, metrics, str(tmp_path / "cli"))
    assert r["exit_code"] == cli.returncode == exit_code
    assert r["passed"] == (exit_code == 0)
    assert r["verdict"] == ("PASS" if exit_code == 0 else "REGRESSION")
    # What the CLI prints: the table, then (on a regression) where the page went.
    assert cli.stdout.startswith(r["table"])
    assert [m["metric"] for m in r["metrics"]] == metrics
    rc = r["metrics"][0]
    with open(base) as f:
        assert rc["base_mean"] == json.load(f)["metrics"]["driving_score"]["mean"]
    assert rc["verdict"] == ("worse (within tolerance)" if exit_code == 0 else "REGRESSED")
    assert r["metrics"][1]["verdict"] == "worse (within noise)"
    if exit_code == 1:
        assert pathlib.Path(r["comparison"]).is_file()
        assert (tmp_path / "cli" / "index.html").is_file()
    else:
        assert r["comparison"] is None


def test_check_of_the_run_against_its_baseline(runs):
    summary, py_out, _ = runs
    r = occloop.check(str(BASELINES / "idm" / "summary.json"), str(py_out / "summary.json"))
    assert r["verdict"] == "PASS"
    assert r["metrics"][0]["metric"] == "collision_rate"
    assert r["metrics"][0]["cand_mean"] == summary["metrics"]["collision_rate"]["mean"]


def test_missing_suite_is_a_value_error_naming_it(tmp_path):
    missing = str(tmp_path / "no-such-suite.yaml")
    with pytest.raises(ValueError) as e:
        occloop.run(missing, planner="idm+gate", out=str(tmp_path / "out"))
    assert missing in str(e.value)
    assert "\n" not in str(e.value)
    cli = subprocess.run([CLI, "run", missing, "--planner", "idm+gate", "--out", str(tmp_path / "cli")],
                         capture_output=True, text=True)
    assert cli.returncode == 2
    assert cli.stderr.strip() == "occloop: " + str(e.value)


def test_other_bad_input_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="no-such-planner"):
        occloop.run(SMOKE, planner="no-such-planner", out=str(tmp_path / "out"))
    with pytest.raises(ValueError, match="missing.json"):
        occloop.check(str(tmp_path / "missing.json"), str(BASELINES / "idm" / "summary.json"))
    with pytest.raises(ValueError, match="prediction folder"):
        occloop.score(str(tmp_path / "no-preds"), dataroot=str(tmp_path), version="v1.0-mini", out=str(tmp_path / "s"))


@pytest.fixture(scope="session")
def scored(tmp_path_factory):
    """A small `occloop gen` tree, predictions written here (the ground truth
    shifted by two voxels, a straight 6-point path; one sample left without
    files), scored from Python and by `occloop score`."""
    base = tmp_path_factory.mktemp("score")
    root = base / "gen"
    subprocess.run([CLI, "--log-level", "warn", "gen", SMOKE, "--out", str(root), "--resolution", "352x128",
                    "--max-duration", "3", "-j", "2"], check=True, stdout=subprocess.DEVNULL)
    pred = base / "pred"
    with open(root / "v1.0-smoke" / "sample.json") as f:
        samples = json.load(f)
    with open(root / "v1.0-smoke" / "scene.json") as f:
        scene_names = {s["token"]: s["name"] for s in json.load(f)}
    for i, s in enumerate(samples[1:]):
        labels = numpy.load(root / "gts" / scene_names[s["scene_token"]] / s["token"] / "labels.npz")
        sem = numpy.roll(labels["semantics"], 2 + i % 3, axis=0)
        d = pred / s["token"]
        d.mkdir(parents=True)
        numpy.savez(d / "occ.npz", semantics=sem, semantics_1s=sem, semantics_2s=sem, semantics_3s=sem)
        with open(d / "traj.json", "w") as f:
            json.dump({"trajectory": [[2.0 * (k + 1), 0.1 * k] for k in range(6)]}, f)
    common = dict(dataroot=str(root), version="v1.0-smoke", split="all", copy_paste=True)
    tables = occloop.score(str(pred), out=str(base / "py"), log_level="warn", **common)
    subprocess.run([CLI, "--log-level", "warn", "score", str(pred), "--dataroot", str(root), "--version",
                    "v1.0-smoke", "--split", "all", "--copy-paste", "--out", str(base / "cli")],
                   check=True, capture_output=True)
    return tables, base


def test_score_returns_tables_json_equal_to_the_cli(scored):
    tables, base = scored
    with open(base / "py" / "tables.json") as f:
        assert tables == json.load(f)
    assert (base / "py" / "tables.json").read_bytes() == (base / "cli" / "tables.json").read_bytes()
    assert (base / "py" / "tables.md").read_bytes() == (base / "cli" / "tables.md").read_bytes()
    assert tables["model"].startswith("score:")
