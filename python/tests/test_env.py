"""occloop.Env: one episode stepped from Python (ctest label python).

A Python planner drives a smoke scenario to the end through the same gate,
fallback, tracker and metrics as a C++ planner; the exact check is a Python
constant-velocity planner (the C++ ConstantVelocityTrajectory formula, so the
same doubles) against `occloop episode --planner constant-velocity[+gate]`:
result.json, timeline.json and steps.jsonl equal but for the planner's name.
"""
import json
import math
import os
import pathlib
import subprocess

import numpy
import pytest

import occloop

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = os.environ.get("OCCLOOP_CLI", str(ROOT / "build" / "apps" / "occloop"))
SCENARIO = str(ROOT / "scenarios" / "smoke" / "hard_braking_lead.yaml")  # the shortest smoke scenario (10 s)


def constant_velocity(obs):
    """core/trajectory.cc ConstantVelocityTrajectory from the observation's ego state, as a 6x2 array."""
    v, w = obs["ego"]["speed_mps"], obs["ego"]["yaw_rate_rps"]
    points = []
    for k in range(6):
        tau = (k + 1) * 0.5
        if abs(w) < 1e-6:
            points.append((v * tau, 0.0))
        else:
            r, th = v / w, w * tau
            points.append((r * math.sin(th), r * (1.0 - math.cos(th))))
    return numpy.array(points)


def drive(env, planner):
    """Runs the episode to done; returns the observations and the step results."""
    obs = env.reset()
    seen, steps = [obs], []
    done = False
    while not done:
        obs, reward, done, info = env.step(planner(obs))
        steps.append((reward, info))
        seen.append(obs)
    return seen, steps


def check_observation(obs):
    assert len(obs["images"]) == 6 and obs["camera_names"][0] == "CAM_FRONT"
    for image in obs["images"]:
        assert image.shape == (180, 320, 3) and image.dtype == numpy.uint8
    assert obs["images"][0].std() > 0  # something was rendered
    assert obs["intrinsics"].shape == (6, 3, 3) and obs["intrinsics"][0][2, 2] == 1.0
    assert obs["cam_to_ego"].shape == (6, 4, 4) and obs["ego_to_world"].shape == (4, 4)
    assert obs["ego_to_world"][0, 3] == pytest.approx(obs["ego"]["x"])
    assert obs["ego_state"].shape == (21,) and obs["ego_state"].dtype == numpy.float32
    assert obs["command"] in (0, 1, 2) and obs["command_name"] in ("left", "straight", "right")


def without_ms(value):
    if isinstance(value, dict):
        return {k: without_ms(v) for k, v in value.items() if not k.endswith("_ms") and k != "sensors"}
    if isinstance(value, list):
        return [without_ms(v) for v in value]
    return value


def read_steps(run_dir):
    with open(run_dir / "steps.jsonl") as f:
        return [without_ms(json.loads(line)) for line in f]


def read_result(run_dir):
    with open(run_dir / "result.json") as f:
        result = json.load(f)
    result.pop("planner")
    result.pop("model", None)
    return result


@pytest.mark.parametrize("gate", [True, False])
def test_python_constant_velocity_equals_the_cpp_planner(tmp_path, gate):
    cache = tmp_path / "cache"
    cli_dir, env_dir = tmp_path / "cli", tmp_path / "env"
    planner = "constant-velocity+gate" if gate else "constant-velocity"
    subprocess.run([CLI, "--log-level", "warn", "episode", SCENARIO, "--planner", planner, "--out", str(cli_dir),
                    "--cache", str(cache)], check=True, stdout=subprocess.DEVNULL)
    env = occloop.Env(SCENARIO, out=str(env_dir), gate=gate, cache=str(cache))
    seen, steps = drive(env, constant_velocity)
    result = env.close()
    check_observation(seen[0])
    assert seen[-1] is None and env.done

    with open(env_dir / "result.json") as f:
        assert result == json.load(f)
    assert result["planner"] == ("model+gate" if gate else "model") and result["model"] == "external"
    assert read_result(env_dir) == read_result(cli_dir)
    assert (env_dir / "timeline.json").read_bytes() == (cli_dir / "timeline.json").read_bytes()
    assert read_steps(env_dir) == read_steps(cli_dir)

    # Per-step terms add up to the episode's metrics; the last info holds them.
    metrics = result["metrics"]
    assert steps[-1][1]["metrics"] == metrics
    assert len(steps) == metrics["decisions"]
    assert sum(r["progress_m"] for r, _ in steps) == pytest.approx(metrics["progress_m"], abs=1e-5)
    assert sum(r["gate_rejected"] for r, _ in steps) == metrics["gate_rejections"]
    assert sum(r["collisions"] for r, _ in steps) == metrics["collision_count"]
    if gate:
        assert all(info["gate"]["source"] in ("candidate", "fallback", "emergency_stop") for _, info in steps)
    else:
        assert all(info["gate"] is None for _, info in steps)


def test_a_missing_trajectory_is_a_model_failure(tmp_path):
    """None (the model failed) is rejected as "nan" by the gate; a bad shape is a ValueError."""
    env = occloop.Env(SCENARIO, out=str(tmp_path / "env"), cache=str(tmp_path / "cache"))
    obs = env.reset()
    with pytest.raises(ValueError, match="6x2"):
        env.step(numpy.zeros((5, 2)))
    obs, reward, done, info = env.step(None)
    assert info["decision"]["reject_reason"] == "nan" and reward["gate_rejected"]
    assert info["gate"]["source"] in ("fallback", "emergency_stop")
    assert not done and obs["t_s"] == 0.5
    result = env.close()  # before done: the part driven
    assert result["status"] == "ok" and result["metrics"]["decisions"] == 1
    assert env.close() is None
    with pytest.raises(ValueError, match="perception"):
        occloop.Env(SCENARIO, out=str(tmp_path / "bad"), perception="model").reset()


MODEL = ROOT / "models" / "preworld-small" / "preworld-small.ckpt"
GATE_FIELDS = ("gate_accepted", "reject_reason", "fallback_status", "emergency_stop")


def close_to(a, b, tol=1e-5):
    """Equal, numbers within tol (nested dicts and lists)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(close_to(a[k], b[k], tol) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(close_to(x, y, tol) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return a is not None and b is not None and abs(a - b) <= tol
    return a == b


@pytest.mark.skipif(not MODEL.is_file(), reason="the shipped model is not in this checkout")
def test_replaying_the_model_runs_candidates(tmp_path):
    """The C++ model+gate run's candidates (steps.jsonl, oracle perception for
    the gate) fed back through the Env: the same decision at every step (gate
    verdict, source, fallback) and the same metrics. steps.jsonl rounds the
    waypoints to 1e-6 m, so positions may differ in the last digit (1e-5
    here); the exact check is the constant-velocity one above."""
    cache, cli_dir = tmp_path / "cache", tmp_path / "cli"
    subprocess.run([CLI, "--log-level", "warn", "episode", SCENARIO, "--model", f"preworld:{MODEL}",
                    "--perception", "oracle", "--render-size", "320x180", "--out", str(cli_dir),
                    "--cache", str(cache)], check=True, stdout=subprocess.DEVNULL)
    with open(cli_dir / "steps.jsonl") as f:
        lines = [json.loads(line) for line in f]
    env = occloop.Env(SCENARIO, out=str(tmp_path / "env"), cache=str(cache))
    obs = env.reset()
    for i, line in enumerate(lines):
        assert obs["t_s"] == line["t_s"]
        obs, _, done, info = env.step(numpy.array(line["decision"]["candidate"]))
        assert done == (i == len(lines) - 1)
        for field in GATE_FIELDS:
            assert info["decision"][field] == line["decision"][field], (i, field)
        assert info["gate"]["source"] == line["gate"]["source"]
        assert close_to(info["decision"]["chosen"], line["decision"]["chosen"])
    result = env.close()
    with open(cli_dir / "result.json") as f:
        cpp = json.load(f)["metrics"]
    assert result["metrics"]["gate_rejections"] == cpp["gate_rejections"]
    assert close_to(result["metrics"], {k: v for k, v in cpp.items() if k in result["metrics"]})
