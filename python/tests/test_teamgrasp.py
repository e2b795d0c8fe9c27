"""The Python module: plans, online changes, errors, and concurrency with
the GIL released. Needs TEAMGRASP_CLI (the teamgrasp executable, to make a
coarse chair cache) and the module on PYTHONPATH; ctest sets both."""
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import teamgrasp

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


@pytest.fixture(scope="session")
def chair(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("cache") / "chair.tgc")
    cli = os.environ.get("TEAMGRASP_CLI", os.path.join(ROOT, "build", "bin", "teamgrasp"))
    subprocess.run([cli, "precompute", os.path.join(ROOT, "examples", "chair", "problem.json"), "-o", out,
                    "--resolution", "coarse", "--seed", "1"], check=True, capture_output=True)
    return out


def test_plan_gives_the_plan_as_python_objects(chair):
    planner = teamgrasp.Planner(chair)
    assert planner.robots == ["youbot_0", "youbot_1", "youbot_2", "youbot_3"]
    assert planner.has_geometry
    r = planner.plan(algorithm="exact", time_limit=5.0)
    assert r.status == "optimal" and r.termination == "optimum proven" and r.has_plan
    ops = r.plan["operations"]
    assert [o["name"] for o in ops] == planner.operations
    i = ops[0]["inputs"][0]
    assert isinstance(i["base"], np.ndarray) and i["base"].shape == (3,)
    assert i["joints"].shape == (len(i["joint_names"]),)
    assert i["grasp_pose"].shape == (4, 4)
    assert np.allclose(i["grasp_pose"][:3, :3] @ i["grasp_pose"][:3, :3].T, np.eye(3), atol=1e-9)
    text = r.to_json()
    assert '"format": "teamgrasp-plan"' in text and '"status": "optimal"' in text


def test_changes_mask_what_they_say(chair):
    planner = teamgrasp.Planner(chair)
    first = planner.plan()
    used = first.plan["operations"][0]["inputs"][0]
    x, y, _ = used["base"]
    box = {"size": [0.3, 0.3, 0.3], "pose": [float(x), float(y), 0.15, 0, 0, 0]}
    second = planner.plan(obstacles=[box])
    assert second.changes["masked_by_obstacles"] > 0
    if second.has_plan:
        assert second.plan["operations"][0]["inputs"][0]["value"] != used["value"]
        assert '"obstacles"' in second.to_json()
    else:
        assert second.status == "infeasible" and second.infeasible_operation
    # The same box as (size, pose).
    assert planner.plan(obstacles=[(box["size"], box["pose"])]).changes["masked_by_obstacles"] == \
        second.changes["masked_by_obstacles"]
    # Values excluded are not used.
    excl = [(i["variable"], i["value"]) for o in first.plan["operations"] for i in o["inputs"]]
    third = planner.plan(excluded=excl)
    assert third.has_plan
    assert not {(i["variable"], i["value"]) for o in third.plan["operations"] for i in o["inputs"]} & set(excl)
    # One robot short: the chair's last operation needs four.
    short = planner.plan(unavailable=["youbot_3"])
    assert short.status == "infeasible"
    assert short.infeasible_operation == "right_side_to_A2"
    assert "right_side_to_A2" in short.reason


def test_errors_are_python_exceptions_with_the_file_and_the_reason(chair, tmp_path):
    with pytest.raises(teamgrasp.Error) as e:
        teamgrasp.Planner(str(tmp_path / "missing.tgc"))
    assert e.value.file == str(tmp_path / "missing.tgc") and e.value.reason
    bad = tmp_path / "bad.tgc"
    bad.write_bytes(b"not a cache at all" * 10)
    with pytest.raises(teamgrasp.Error):
        teamgrasp.Planner(str(bad))
    planner = teamgrasp.Planner(chair)
    with pytest.raises(teamgrasp.Error) as e:
        planner.plan(unavailable=["youbot_9"])
    assert "youbot_9" in e.value.reason and e.value.file == chair
    with pytest.raises(teamgrasp.Error):
        planner.plan(excluded=[("no/such", 0)])
    with pytest.raises(teamgrasp.Error):
        planner.plan(obstacles=[{"size": [0, 1, 1], "pose": [0, 0, 0, 0, 0, 0]}])
    with pytest.raises(ValueError):
        planner.plan(algorithm="fastest")
    with pytest.raises(ValueError):
        planner.plan(obstacles=[{"size": [1, 1]}])


def test_threads_plan_at_once_with_the_gil_released(chair):
    planner = teamgrasp.Planner(chair)
    expected = planner.plan(algorithm="exact", seed=3, threads=1).to_json()
    def strip(text):  # timings differ between runs
        return [l for l in text.splitlines() if "_s\"" not in l and "seconds" not in l and "\"t\"" not in l]
    results, errors = [], []
    stop = threading.Event()
    def work():
        try:
            for _ in range(500):  # until this thread has ticked enough (or a bound)
                if stop.is_set():
                    break
                results.append(strip(planner.plan(algorithm="exact", seed=3, threads=1).to_json()))
        except Exception as exc:  # pragma: no cover
            errors.append(exc)
    threads = [threading.Thread(target=work) for _ in range(4)]
    # While they search, this thread keeps running Python: the GIL is free.
    # (It counts its own turns while any worker is alive, however fast the
    # plans are; a planner that held the GIL would starve it.)
    ticks = 0
    for t in threads:
        t.start()
    while ticks < 20 and any(t.is_alive() for t in threads):
        ticks += 1
        time.sleep(0.0005)
    stop.set()
    for t in threads:
        t.join()
    assert not errors
    assert len(results) >= 4 and all(r == strip(expected) for r in results)
    assert ticks == 20


def test_a_stop_source_and_the_callback_end_a_search(chair):
    planner = teamgrasp.Planner(chair)
    stop = teamgrasp.StopSource()
    def first(_imp):
        stop.request_stop()
        return True
    r = planner.plan(algorithm="anytime", time_limit=30, stop=stop, on_improvement=first)
    assert r.termination == "cancelled" and r.has_plan
    seen = []
    r = planner.plan(algorithm="anytime", time_limit=30, on_improvement=lambda imp: (seen.append(imp), False)[1])
    assert r.termination == "stopped by the callback" and len(seen) == 1
    assert seen[0]["algorithm"] == "anytime"
