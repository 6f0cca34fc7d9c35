"""Sweeps (contactopt.sweep): Dask and serial runs give one table, reruns complete what is missing.

Tasks are tiny Fig. 8 networks (contactopt.library) solved and analysed, so that the
cluster start-up dominates; the clusters have 2 single-threaded worker processes.
"""

from __future__ import annotations

import json
import logging
import math
import os
import sys
from pathlib import Path
from typing import Any

import pytest

from contactopt.cli import main
from contactopt.errors import OptionError
from contactopt.sweep import load_config, load_result, read_table, run_sweep, task_hash

# columns that differ between two runs of the same task: wall times and the worker
UNSTABLE = ("seconds", "worker", "solve.build_time", "solve.solve_time")


def tiny(extra_grid: dict[str, list[Any]] | None = None, **sweep: Any) -> dict[str, Any]:
    """A sweep of tiny Fig. 8 networks (5 x 5 disks): 2 removals x 2 methods x 2 seeds."""
    return {
        "sweep": {"stages": ["library", "solve", "analyse"], "seeds": 2, **sweep},
        "library": {"network": "fig8_network", "ny": 5, **({} if "nx" in (extra_grid or {}) else {"nx": 5})},
        "solve": {"formulation": "min_norm"},
        "analyse": {"n_boot": 10},
        "grid": {"library": {"removal": [0.05, 0.2], **(extra_grid or {})}, "solve": {"method": ["clarabel", "osqp"]}},
    }


def die_once(network: Any, flag: str) -> dict[str, Any]:
    """A ``python`` stage that kills its own worker process the first time any task calls it."""
    try:
        fd = os.open(flag, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return {"n_contacts_seen": network.n_contacts}
    os.close(fd)
    os._exit(1)


def same_tables(a: list[dict[str, str]], b: list[dict[str, str]], key: str = "hash") -> None:
    assert [r[key] for r in a] == [r[key] for r in b]
    for ra, rb in zip(a, b):
        assert set(ra) == set(rb)
        for k in ra:
            if k in UNSTABLE:
                continue
            try:
                fa, fb = float(ra[k]), float(rb[k])
            except ValueError:
                assert ra[k] == rb[k], k
            else:
                assert (math.isnan(fa) and math.isnan(fb)) or math.isclose(fa, fb, rel_tol=1e-9, abs_tol=1e-12), k


def test_local_cluster_gives_the_serial_table_and_reports_failures(tmp_path: Path) -> None:
    from distributed import LocalCluster

    cfg = tiny({"nx": [1, 5]})  # nx = 1 raises in fig8_network: 8 of the 16 tasks fail
    serial = run_sweep(cfg, out=tmp_path / "serial", scheduler="serial")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.CRITICAL) as cluster:
        dask = run_sweep(cfg, out=tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert serial.n_tasks == dask.n_tasks == 16
    assert len(serial.rows) == len(dask.rows) == 8
    same_tables(read_table(tmp_path / "serial" / "results.csv"), read_table(tmp_path / "dask" / "results.csv"))
    same_tables(read_table(tmp_path / "serial" / "pooled.csv"), read_table(tmp_path / "dask" / "pooled.csv"),
                "group")
    for res in (serial, dask):
        assert len(res.failures) == 8 and not res.ok
        for f in res.failures:
            assert f["params"]["library.nx"] == 1 and f["seed"] in (0, 1)
            assert "NetworkError: fig8_network: need nx, ny >= 2, got nx=1" in f["error"]
        saved = json.loads((res.folder / "failures.json").read_text())
        assert sorted(f["hash"] for f in saved) == sorted(f["hash"] for f in res.failures)
    assert (tmp_path / "dask" / "pooled_distribution.png").stat().st_size > 0
    rows = read_table(tmp_path / "dask" / "pooled.csv")
    assert len(rows) == 4 and all(int(r["n_tasks"]) == 2 for r in rows)  # removal x method, seeds pooled


def test_killed_worker_then_rerun_completes_without_duplicates(tmp_path: Path) -> None:
    import dask

    cfg = tiny()
    cfg["sweep"]["stages"].append("python")
    cfg["python"] = {"function": f"{__name__}:die_once", "flag": str(tmp_path / "killed.flag")}
    out = tmp_path / "out"
    # a dead worker fails its task at once (no retry by Dask), so the rerun has something to complete
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        first = run_sweep(cfg, out=out, n_workers=2)
    assert (tmp_path / "killed.flag").exists()
    assert first.scheduler == "local" and first.n_run == 8
    # the dead worker's tasks fail (the one that killed it, and any other it had been given)
    killed = len(first.failures)
    assert killed >= 1 and all("KilledWorker" in f["error"] for f in first.failures)
    assert len(first.rows) == 8 - killed
    again = run_sweep(cfg, out=out, scheduler="serial")
    assert again.n_skipped == 8 - killed and again.n_run == killed and not again.failures and again.ok
    rows = read_table(out / "results.csv")
    hashes = [r["hash"] for r in rows]
    assert len(hashes) == len(set(hashes)) == 8
    assert sorted(hashes) == sorted(task_hash(t) for t in load_config(cfg).tasks())
    assert len(list((out / "tasks").glob("*.json"))) == 8
    assert not list((out / "tasks").glob(".*.tmp"))  # no partial file left behind
    assert all(int(r["python.n_contacts_seen"]) == int(r["library.n_contacts"]) for r in rows)


def test_corrupt_results_are_detected_and_recomputed(tmp_path: Path) -> None:
    cfg = tiny(save_networks=True)
    out = tmp_path / "out"
    first = run_sweep(cfg, out=out, scheduler="serial")
    assert first.ok and first.n_run == 8
    before = {r["hash"]: r for r in read_table(out / "results.csv")}
    tasks = load_config(cfg).tasks()
    h = [task_hash(t) for t in tasks[:4]]
    truncated = out / "tasks" / f"{h[0]}.json"
    truncated.write_text(truncated.read_text()[:200])                   # a partial write
    altered = out / "tasks" / f"{h[1]}.json"
    data = json.loads(altered.read_text())
    data["figures"]["analyse"]["beta"] += 1.0                           # valid JSON, wrong content
    altered.write_text(json.dumps(data))
    npz = out / "networks" / f"{h[2]}.npz"
    npz.write_bytes(npz.read_bytes()[:-10])                            # a truncated network file
    (out / "tasks" / f"{h[3]}.json").unlink()                           # never written
    assert load_result(out, tasks[0], True)[1].startswith("unreadable")
    assert load_result(out, tasks[1], True)[1].startswith("checksum mismatch")
    assert load_result(out, tasks[2], True)[1] == "network file altered"

    again = run_sweep(cfg, out=out, scheduler="serial")
    assert again.n_run == 4 and again.n_skipped == 4 and again.ok
    reasons = {r["hash"]: r["reason"] for r in again.recomputed}
    assert set(reasons) == set(h[:3])
    after = {r["hash"]: r for r in read_table(out / "results.csv")}
    assert set(after) == set(before) and len(after) == 8
    same_tables([before[k] for k in sorted(before)], [after[k] for k in sorted(after)])
    assert run_sweep(cfg, out=out, scheduler="serial").n_run == 0


def test_task_hash_is_the_full_parameters(tmp_path: Path) -> None:
    tasks = load_config(tiny()).tasks()
    assert len({task_hash(t) for t in tasks}) == len(tasks) == 8
    twice = tiny()
    twice["sweep"]["seeds"] = [0, 1, 0]  # a repeated seed is the same task
    assert [task_hash(t) for t in load_config(twice).tasks()] == [task_hash(t) for t in tasks]
    other = tiny()
    other["analyse"]["n_boot"] = 11
    assert not {task_hash(t) for t in load_config(other).tasks()} & {task_hash(t) for t in tasks}


@pytest.mark.parametrize("edit, message", [
    (lambda c: c["solve"].update(methd="clarabel"), "solve.methd: unknown key"),
    (lambda c: c["solve"].update(formulation="least"), "solve.formulation: expected one of"),
    (lambda c: c["grid"]["solve"].update(method=["clarabel", "nope"]), "grid.solve.method: expected one of"),
    (lambda c: c["library"].update(size=3), "library.size: not an argument of fig8_network"),
    (lambda c: c["sweep"].update(stages=["solve"]), "sweep.stages: the chain must start with one of"),
    (lambda c: c.update(plot={}), "[plot]: unknown section"),
    (lambda c: c["grid"].update(generate={"n": [10]}), "grid.generate.n: stage 'generate' is not in sweep.stages"),
    (lambda c: c["sweep"].update(seeds=0), "sweep.seeds: expected a count >= 1"),
])
def test_bad_config_names_the_key(edit: Any, message: str) -> None:
    cfg = tiny()
    edit(cfg)
    with pytest.raises(OptionError) as exc:
        load_config(cfg)
    assert message in str(exc.value)


def test_command_line_serial_summary_and_bad_config(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "small.toml"
    config.write_text("""
[sweep]
stages = ["library", "solve", "analyse"]
seeds = [3]

[library]
network = "fig8_network"
ny = 5

[analyse]
n_boot = 10

[grid]
library.nx = [1, 5]
""")
    rc = main(["sweep", str(config), "--serial", "--no-progress"])
    out = capsys.readouterr().out
    assert rc == 1
    assert "sweep: 2 tasks, 0 already complete, 2 run (serial, 1 worker(s)), 1 complete, 1 failed" in out
    assert "(library.nx=1, seed=3): NetworkError: fig8_network: need nx, ny >= 2" in out
    assert (tmp_path / "small" / "results.csv").exists()  # default folder: the config's name beside it
    rc = main(["sweep", str(config), "--serial", "--json", "--out", str(tmp_path / "elsewhere")])
    cap = capsys.readouterr()
    rep = json.loads(cap.out)
    assert rc == 1 and rep["n_complete"] == 1 and rep["failures"][0]["params"] == {"library.nx": 1}
    assert "sweep" in cap.err and "2/2" in cap.err  # the progress over tasks

    config.write_text(config.read_text().replace("n_boot", "nboot"))
    assert main(["sweep", str(config), "--serial"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"contactopt sweep: {config}: analyse.nboot: unknown key; expected one of xi, exclude_walls, "
                   "floor, x_min, n_boot, boot_seed, volume, friction"]


def test_example_config_parses() -> None:
    example = Path(__file__).resolve().parent.parent / "examples" / "sweep.toml"
    cfg = load_config(example)
    assert cfg.stages[0] == "library" and len(cfg.tasks()) == len(cfg.seeds) * math.prod(map(len, cfg.grid.values()))


def test_generate_stage_runs_a_protocol_per_seed(tmp_path: Path) -> None:
    # a few hundred MD steps of a 20-disk biaxial compression: the stage, not the packing, is tested
    cfg = {"sweep": {"stages": ["generate"], "seeds": [1, 2]},
           "generate": {"protocol": "biaxial", "n": 20, "max_compress_steps": 300, "max_relax_steps": 10,
                        "kernel": "numpy"},
           "grid": {"generate": {"mu_pp": [0.1, 0.4]}}}
    res = run_sweep(cfg, out=tmp_path, scheduler="serial")
    assert res.ok and len(res.rows) == 4
    for row in res.rows:
        assert row["generate.status"] == "max_steps" and row["generate.n_particles"] == 20
        assert row["generate.steps"] >= 300
    bad = {**cfg, "generate": {**cfg["generate"], "radius": 1.0}}
    with pytest.raises(OptionError, match="generate.radius: not a field of protocol 'biaxial' nor a generate option"):
        load_config(bad)


def test_read_stage_paths_relative_to_the_config_and_parquet(tmp_path: Path) -> None:
    import contactopt as co
    from contactopt.library import fig8_network

    for s in (0, 1):
        co.write(fig8_network(nx=5, ny=5, removal=0.1, seed=s), tmp_path / f"net{s}.npz")
    config = tmp_path / "read.toml"
    config.write_text('[sweep]\nstages = ["read", "solve", "analyse"]\n\n[analyse]\nn_boot = 0\n\n'
                      '[grid]\nread.path = ["net0.npz", "net1.npz"]\n')
    res = run_sweep(config, scheduler="serial")
    assert res.ok and res.folder == tmp_path.resolve() / "read"
    assert [r["read.path"] for r in res.rows] == [str(tmp_path.resolve() / f"net{s}.npz") for s in (0, 1)]
    assert res.rows[0]["analyse.beta"] != res.rows[1]["analyse.beta"]
    pq = pytest.importorskip("pyarrow.parquet")
    table = pq.read_table(res.files["results_parquet"]).to_pylist()
    assert [r["hash"] for r in table] == [r["hash"] for r in res.rows]
    assert [r["analyse.beta"] for r in table] == [r["analyse.beta"] for r in res.rows]


def test_pooling_leaves_out_unsolved_tasks(tmp_path: Path) -> None:
    # with 30 % of its contacts removed, this Fig. 8 network of seed 0 has no static solution (seed 2 has):
    # the forces of an infeasible solve are the NNLS certificate, not a force network
    cfg = {"sweep": {"stages": ["library", "solve", "analyse"], "seeds": [0, 2]},
           "library": {"network": "fig8_network", "nx": 5, "ny": 5, "removal": 0.3},
           "solve": {"formulation": "min_norm"}, "analyse": {"n_boot": 0}}
    res = run_sweep(cfg, out=tmp_path, scheduler="serial")
    assert res.ok and [r["solve.status"] for r in res.rows] == ["infeasible", "solved"]
    (row,) = read_table(tmp_path / "pooled.csv")
    assert row["n_tasks"] == "1" and row["n_unsolved"] == "1"
    assert int(row["n_contacts"]) == res.rows[1]["analyse.n_used"]


def test_optional_modules_hidden(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    # without tqdm, pyarrow and distributed: a progress line, no Parquet file, serial runs, a cluster says why not
    for name in ("tqdm", "pyarrow", "pyarrow.parquet", "distributed"):
        monkeypatch.setitem(sys.modules, name, None)
    cfg = tiny()
    cfg["grid"] = {"library": {"removal": [0.05]}, "solve": {"method": ["clarabel"]}}
    rep = run_sweep(cfg, tmp_path / "s", scheduler="serial", progress=True)
    assert rep.ok and len(rep.rows) == 2
    assert not (tmp_path / "s" / "results.parquet").exists() and (tmp_path / "s" / "results.csv").exists()
    assert "sweep: 2/2 tasks done, 0 failed" in capsys.readouterr().err
    with pytest.raises(OptionError, match="needs the 'distributed' package"):
        run_sweep(tiny(), tmp_path / "c")
