"""scripts/results.py: the extracts of finished evaluations and the tables made from them (ctest results_test)."""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import results  # noqa: E402


def write(path, obj):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(obj if isinstance(obj, str) else json.dumps(obj))


def open_run(tmp_path, reported_l2):
    """An openloop folder with two samples whose 3 s L2 is 5 m (3-4-5) and 0 m; their mean is 2.5 m."""
    run = tmp_path / "open-run"
    gt = [[0.0, 0.0]] * 6
    lines = [{"token": "a", "planning": {"pred": [[0, 0]] * 5 + [[3.0, 4.0]], "gt": gt}, "planning_constant_velocity": [[0, 0]] * 6},
             {"token": "b", "planning": {"pred": [[0, 0]] * 6, "gt": gt}, "planning_constant_velocity": [[0, 0]] * 5 + [[0.0, 2.0]]}]
    write(str(run / "samples.jsonl"), "".join(json.dumps(s) + "\n" for s in lines))
    write(str(run / "tables.json"), {"table3_planning": {"l2_at_m_3s": reported_l2, "collision_stp3_pct_avg": 1.0},
                                     "table3_planning_constant_velocity": {"l2_at_m_3s": 1.0, "collision_stp3_pct_avg": 2.0}})
    data = tmp_path / "data"
    write(str(data / "v1.0-default" / "sample.json"), [{"token": "a", "scene_token": "s1"}, {"token": "b", "scene_token": "s2"}])
    write(str(data / "v1.0-default" / "scene.json"), [{"token": "s1", "name": "cut_in-s0"}, {"token": "s2", "name": "cut_in-s1"}])
    return str(run), str(data)


def test_open_extract_keeps_each_samples_scene_and_l2_at_3s(tmp_path):
    run, data = open_run(tmp_path, 2.5)
    out = str(tmp_path / "store" / "open" / "m.json")
    assert results.extract(run, data, out) == 0
    e = json.load(open(out))
    assert e["kind"] == "open"
    assert e["tables"]["table3_planning"]["l2_at_m_3s"] == 2.5
    assert e["l2_3s"] == {"a": {"scene": "cut_in-s0", "planning": 5.0, "planning_constant_velocity": 0.0},
                          "b": {"scene": "cut_in-s1", "planning": 0.0, "planning_constant_velocity": 2.0}}


def test_open_extract_refuses_a_mean_other_than_the_reported_one(tmp_path):
    run, data = open_run(tmp_path, 2.6)
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "results.py"), "--extract", run, data,
                           str(tmp_path / "x.json")], capture_output=True, text=True)
    assert proc.returncode != 0
    assert "averages 2.500000, occloop reported 2.600000" in proc.stderr
    assert not (tmp_path / "x.json").exists()


def closed_run(tmp_path, name, scores):
    run = tmp_path / name
    metric = {"mean": sum(scores) / len(scores), "ci_low": min(scores), "ci_high": max(scores), "n": len(scores)}
    write(str(run / "summary.json"), {"format": "occloop.summary/1", "runs_ok": len(scores), "runs_failed": 0,
                                      "metrics": {"driving_score": metric, "collision_rate": metric}})
    for i, s in enumerate(scores):
        write(str(run / "scenarios" / f"r{i}" / "result.json"),
              {"status": "ok", "scenario": f"sc{i % 2}", "metrics": {"driving_score": s}})
    write(str(run / "scenarios" / "failed" / "result.json"), {"status": "failed", "scenario": "sc0"})
    return str(run)


def test_closed_extract_groups_the_ok_runs_driving_scores_by_scenario(tmp_path):
    out = str(tmp_path / "store" / "closed" / "idm.json")
    results.extract(closed_run(tmp_path, "idm", [0.1, 0.2, 0.3]), None, out)
    e = json.load(open(out))
    assert e["driving_score_by_scenario"] == {"sc0": [0.1, 0.3], "sc1": [0.2]}
    assert e["summary"]["runs_ok"] == 3
    assert results.closed_summary(str(tmp_path / "store"), "idm")["metrics"]["driving_score"]["mean"] == pytest.approx(0.2)


def test_tables_come_from_the_store_and_name_what_is_missing_as_pending(tmp_path):
    store = str(tmp_path / "store")
    results.extract(closed_run(tmp_path, "idm", [0.1, 0.2, 0.3]), None, os.path.join(store, "closed", "idm.json"))
    out = results.gather(store)
    rows = {r["run"]: r for r in out["closed_loop"]}
    assert rows["idm"]["metrics"]["driving_score"] == {"mean": pytest.approx(0.2), "ci": [0.1, 0.3], "n": 3}
    assert rows["expert"]["metrics"] is None
    assert "expert" in results.pending_names(out)
    assert out["open_vs_closed"] is None  # fewer than three entries evaluated both ways


def variant(forecast, miou):
    return {"forecast_miou": forecast, "copy_paste_forecast_miou": None, "miou": miou}


def test_the_leave_one_out_finding_says_each_component_carries_the_forecasts_only_when_each_does():
    table6 = {"epoch1": variant([13.0, 11.0, 9.0], 13.3), "noego": variant([12.6, 5.4, 4.7], 11.8),
              "ft-notraj-100pct-s0": variant([13.3, 4.2, 3.7], 14.4), "ft-scratch-100pct-s0": variant([12.9, 5.8, 4.8], 12.7)}
    base = {"closed_loop": [], "open_vs_closed": None, "table5": {}, "table4": {}}
    line = [f for f in results.findings(dict(base, table6=table6)) if "1 s" in f and "component" in f]
    assert len(line) == 1
    assert line[0].startswith("- **Each component carries the forecasts beyond 1 s**")
    assert "4.20 / 3.70 without trajectory supervision" in line[0]
    assert "current occupancy scores higher (14.40 against 13.30 mIoU" in line[0]
    # One component whose forecasts hold up at 3 s: the claim is not made.
    table6["noego"] = variant([12.6, 5.4, 9.5], 11.8)
    line = [f for f in results.findings(dict(base, table6=table6)) if "1 s" in f and "component" in f]
    assert line[0].startswith("- **Forecasts beyond 1 s, component by component**")
    assert "fall away" not in line[0]
