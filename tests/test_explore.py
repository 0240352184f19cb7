"""`coordasm explore` / core.explore on Dask: a local cluster with a worker killed mid-run, Ctrl-C then
--resume on a `dask scheduler` + two `dask worker` processes on 127.0.0.1, and bad input.

Small and fast on purpose: the box in 3 parts, teeth 3, seed 0 (about 8 s a design alone)."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import psutil
import pyarrow.parquet as pq
import pytest

import core
from core.cli import main

VENV_BIN = Path(sys.executable).parent
FAST = dict(parts=3, seeds=[0], teeth=[3])


def _rows(out: Path) -> list[dict]:
    p = out / "results.parquet"
    return pq.read_table(p).to_pylist() if p.exists() else []


def _env() -> dict:
    return {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(Path(core.__file__).parents[1]), os.environ.get("PYTHONPATH", "")]),
    }


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _verify_best(out: Path, res_dict: dict) -> None:
    """The best design's exported STEP passes core.verify with its own directions (independent of the run)."""
    best = out / res_dict["pareto"][0]["folder"]
    directions = json.loads((best / "design.json").read_text())["directions"]
    report = core.verify([str(best / "assembly.step")], directions=directions)
    assert report.unique_coordinate_motion, report.reason


def _kill_one_worker_when_busy(out: Path, killed: list, stop: threading.Event) -> None:
    """SIGKILL one worker process of this test's LocalCluster once the first result is in (the others are
    then mid-task)."""
    me = psutil.Process()
    while not stop.is_set():
        if _rows(out):
            workers = [p for p in me.children(recursive=True) if "spawn_main" in " ".join(p.cmdline())]
            if workers:
                victim = workers[0]
                killed.append(victim.pid)
                victim.kill()
                return
        time.sleep(0.2)


def test_local_cluster_budget_6_survives_a_killed_worker(tmp_path):
    out = tmp_path / "run"
    killed: list[int] = []
    stop = threading.Event()
    killer = threading.Thread(target=_kill_one_worker_when_busy, args=(out, killed, stop), daemon=True)
    killer.start()
    try:
        res = core.explore("box", out=out, budget=6, workers=2, progress=False, **FAST)
    finally:
        stop.set()
        killer.join(timeout=5)
    assert killed, "no worker was killed"
    rows = _rows(out)
    assert len(rows) == 6 and len({r["id"] for r in rows}) == 6  # nothing lost, nothing duplicated
    assert all(r["status"] == "done" for r in rows), [r["error"] for r in rows]
    assert len({r["worker"] for r in rows}) >= 2
    d = res.to_dict()
    assert d["valid"] == sum(1 for r in rows if r["valid"]) >= 1
    # every valid row carries its metrics; the Pareto set is not dominated by any valid row
    for r in rows:
        if r["valid"]:
            assert r["sliding_area"] > 0 and r["design_time"] > 0 and r["thin_ok"] is True
            # the thinnest wall is measured only below tau: None where no part has thinner material
            assert r["min_thickness"] is None or r["min_thickness"] > 0
    for p in d["pareto"]:
        assert not any(
            r["valid"]
            and r["sliding_area"] >= p["sliding_area"]
            and r["design_time"] <= p["design_time"]
            and (r["sliding_area"], r["design_time"]) != (p["sliding_area"], p["design_time"])
            for r in rows
        )
    _verify_best(out, d)
    assert (out / "contact_sheet.png").stat().st_size > 10_000
    assert sorted(p.name for p in (out / "pareto").iterdir()) == sorted(Path(p["folder"]).name for p in d["pareto"])
    csv_lines = (out / "results.csv").read_text().strip().splitlines()
    assert len(csv_lines) == 7
    assert res.client_cpu < res.worker_cpu  # the designs ran in the workers


@pytest.mark.parametrize("workers", [2, 1])
def test_a_candidate_that_crashes_its_worker_twice_is_recorded_as_failed(tmp_path, workers):
    """Two worker deaths on one candidate (cluster.ALLOWED_FAILURES = 1): that row is failed with the error,
    it was tried exactly twice, and the other candidates are done.  With one worker the healthy candidate
    waits on the very worker that dies twice (and the shape dies with it): neither death may count against it."""
    from explore_faults import CrashOneCandidate

    from core.explore.cluster import open_client

    faults = tmp_path / "faults"
    faults.mkdir()
    out = tmp_path / "run"
    with open_client(workers=workers) as client:
        client.register_plugin(CrashOneCandidate(str(faults)), name="crash-one-candidate")
        res = core.explore("box", out=out, budget=2, client=client, progress=False, **FAST)
    rows = _rows(out)
    assert len(rows) == 2 and len({r["id"] for r in rows}) == 2
    failed = [r for r in rows if r["status"] == "failed"]
    assert len(failed) == 1 and res.failed == 1
    assert "KilledWorker" in failed[0]["error"] and failed[0]["valid"] is False
    assert len((faults / "attempts").read_text().split()) == 2  # first run, one retry, then recorded
    assert all(r["status"] == "done" for r in rows if r is not failed[0])


@pytest.fixture(scope="module")
def dask_cluster():
    """`dask scheduler` and two `dask worker` processes on 127.0.0.1, terminated in any case."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {
        **_env(),
        "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1",
        "DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION": "1.0",
    }
    procs = [
        subprocess.Popen(
            [str(VENV_BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    try:
        from distributed import Client

        deadline = time.monotonic() + 60
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                assert time.monotonic() < deadline, "dask scheduler did not start"
                time.sleep(0.3)
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [str(VENV_BIN / "dask"), "worker", address, "--nthreads", "1", "--no-dashboard"],
                    env=env,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=120)
        yield address
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_ctrl_c_then_resume_on_a_dask_cluster_redoes_nothing(tmp_path, dask_cluster):
    """On the members of the gallery's L joint (their axes, then neighbouring sets), one part per member."""
    out = tmp_path / "run"
    cmd = [
        str(VENV_BIN / "coordasm"),
        "explore",
        "joint_l",
        "--seeds",
        "0",
        "--teeth",
        "3",
        "--quiet",
        "--budget",
        "3",
        "--out",
        str(out),
    ]
    # the first run on its own LocalCluster (Ctrl-C there stops its workers too), the rest on the cluster
    first = subprocess.Popen(
        cmd + ["--workers", "2"],
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 240
        while not _rows(out):
            assert first.poll() is None, first.communicate()
            assert time.monotonic() < deadline, "no result within the time bound"
            time.sleep(0.2)
        os.killpg(first.pid, signal.SIGINT)  # what Ctrl-C in a terminal does: the whole process group
        _, err = first.communicate(timeout=60)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 130, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    kept = _rows(out)
    assert 1 <= len(kept) < 3
    cmd += ["--scheduler", dask_cluster]
    second = subprocess.run(cmd + ["--resume", "--json"], env=_env(), capture_output=True, text=True, timeout=300)
    assert second.returncode == 0, second.stderr
    summary = json.loads(second.stdout)
    assert summary["skipped"] == len(kept) and summary["new"] == 3 - len(kept)
    rows = _rows(out)
    assert len(rows) == 3 and len({r["id"] for r in rows}) == 3
    assert rows[: len(kept)] == kept  # the finished results are kept as they were, not redone
    assert {r["worker"] for r in rows[len(kept) :]}.isdisjoint({r["worker"] for r in kept})  # ran on the cluster
    assert all(r["source"].startswith("members") for r in rows)  # rows come in the order they finished
    axes = [r for r in rows if r["source"] == "members"]
    assert len(axes) == 1 and json.loads(axes[0]["directions"]) == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]  # the L's rails
    best = json.loads((out / summary["pareto"][0]["folder"] / "design.json").read_text())
    assert [p["label"] for p in best["parts"]] == ["rail x", "rail y"]  # one part per member, its label kept
    _verify_best(out, summary)
    # a third run has nothing left to do: it only ranks
    third = subprocess.run(cmd + ["--resume", "--json"], env=_env(), capture_output=True, text=True, timeout=120)
    assert third.returncode == 0 and json.loads(third.stdout)["new"] == 0
    assert _rows(out) == rows


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--budget", "0"], "--budget"),
        (["--objective", "sliding_area,beauty"], "unknown objective 'beauty'"),
        (["--scheduler", f"tcp://127.0.0.1:{_free_port()}"], "cannot connect"),
        (["--scheduler", "localhost:8786"], "tcp://HOST:PORT"),
        (["--objective", "setups"], "--process cnc3"),
        (["--friction", "-1"], "--friction"),
        (["--workers", "0"], "--workers"),
        (["--parts", "3,one"], "--parts"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_starts_nothing(tmp_path, capsys, extra, match):
    out = tmp_path / "out"
    argv = ["explore", "box", "--parts", "3", "--out", str(out), *extra]
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    _, err = capsys.readouterr()
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and match in lines[0], err
    assert not out.exists()


def test_existing_results_need_resume(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.parquet").write_bytes(b"x")
    assert main(["explore", "box", "--parts", "3", "--out", str(out)]) == 2
    assert "--resume" in capsys.readouterr().err


def test_candidates_are_stable_distinct_and_well_spread():
    from core.explore.candidates import generate, min_angle_deg

    a = generate([3, 4], 12, seeds=[0, 1], max_faces=[3, 4])
    b = generate([3, 4], 12, seeds=[0, 1], max_faces=[3, 4])
    assert [c.id for c in a] == [c.id for c in b] and len({c.id for c in a}) == 12
    assert {c.parts for c in a} == {3, 4}
    assert any(c.source == "preset tetra4" for c in a) and any(c.source.startswith("rotation") for c in a)
    for c in a:
        d = np.asarray(c.directions)
        assert np.allclose(np.linalg.norm(d, axis=1), 1.0) and min_angle_deg(d) >= 25.0
    # a larger budget keeps the first sets with the first seed and teeth count
    assert {c.id for c in generate([3], 2, seeds=[0], max_faces=[3])} <= {
        c.id for c in generate([3], 5, seeds=[0], max_faces=[3])
    }


def test_pareto_against_brute_force():
    from core.explore.ranking import best, fronts, pareto

    rng = np.random.default_rng(3)
    rows = [
        {
            "id": f"{i:02d}",
            "valid": bool(rng.random() > 0.2),
            "sliding_area": float(rng.integers(0, 6)),
            "design_time": float(rng.integers(0, 6)),
        }
        for i in range(40)
    ]
    got = {r["id"] for r in pareto(rows, ["sliding_area", "time"])}
    valid = [r for r in rows if r["valid"]]
    # brute force: r is kept iff no valid row has more-or-equal area and less-or-equal time, one strictly
    want = {
        r["id"]
        for r in valid
        if not any(
            (o["sliding_area"] >= r["sliding_area"] and o["design_time"] <= r["design_time"])
            and (o["sliding_area"] > r["sliding_area"] or o["design_time"] < r["design_time"])
            for o in valid
        )
    }
    assert got == want
    layers = fronts(rows, ["sliding_area", "time"])
    assert {r["id"] for r in layers[0]} == want and sum(len(f) for f in layers) == len(valid)
    assert best(rows, ["sliding_area", "time"])["id"] == pareto(rows, ["sliding_area", "time"])[0]["id"]


def test_member_sets_are_the_axes_then_tilted_neighbours():
    from itertools import islice

    from core.explore.candidates import NEIGHBOUR_DEG, direction_sets

    axes = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    sets = list(islice(direction_sets(3, np.random.default_rng(0), member_axes=axes), 4))
    assert sets[0][0] == "members" and np.allclose(sets[0][1], axes)
    for name, d in sets[1:]:
        assert name.startswith("members tilt")
        angles = np.degrees(np.arccos(np.clip(np.sum(d * axes, axis=1), -1, 1)))
        assert np.allclose(angles, NEIGHBOUR_DEG)
    held = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 0]])  # a held member keeps its zero direction
    _, d = list(islice(direction_sets(3, np.random.default_rng(0), member_axes=held), 2))[1]
    assert not d[2].any() and np.allclose(np.linalg.norm(d[:2], axis=1), 1.0)
