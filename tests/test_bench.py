"""`swarmscout bench` and its building blocks (small settings: a smoke test, not a timing)."""

from __future__ import annotations

import json

from swarmscout.bench import plot, run_bench
from swarmscout.cli import main
from swarmscout.planners import BatchPlanner


def test_run_bench_reports_every_part(tmp_path):
    res = run_bench(drones=(4,), planners=("coverage",), runs=20, repeats=2, reference_budget=0.2,
                    scaling=(10, 60), reproduce=False, python_drones=4, python_runs=20, network_drones=4)
    (row,) = res["rates"]
    # the protocol network side by side with the ideal one
    (net,) = res["network"]
    assert net["drones"] == 4 and net["ideal"] > 0 and net["protocol"] > 0
    # the cost is that of paired rounds: the median of each round's ideal over protocol rate
    assert len(net["costs"]) == 2 and net["cost_min"] <= net["cost"] <= net["cost_max"]
    assert net["cost"] == (net["costs"][0] + net["costs"][1]) / 2
    # the Python planners side by side with the built-in one, on 1 and 2 threads
    py = res["python_planners"]
    assert [(r["form"], r["threads"]) for r in py] == [
        (form, t) for t in (1, 2) for form in ("built in", "per mission", f"batched ({BatchPlanner.batch_size})")]
    assert all(r["median"] > 0 for r in py) and [r["slowdown"] for r in py if r["form"] == "built in"] == [1.0, 1.0]
    assert all(r["overhead"]["calls"] > 0 for r in py if r["form"] != "built in")
    assert row["drones"] == 4 and len(row["rates"]) == 2 and row["median"] > 0
    assert row["reference_runs"] >= 1 and row["speedup"] > 0
    assert [p["drones"] for p in res["scaling"]] == [10, 60]
    assert all(p["ns_per_drone_increment"] > 0 for p in res["scaling"])
    res["growth"] = {"runs": [{"runs": 10, "seconds": 0.1}], "mission": [{"mission_time": 100.0, "seconds": 0.1}]}
    plot(res, str(tmp_path / "p.png"))
    assert (tmp_path / "p.png").stat().st_size > 1000


def test_bench_cli_json(capsys):
    code = main(["bench", "--drones", "3", "--runs", "10", "--repeats", "1", "--reference-budget", "0",
                 "--scaling", "10", "--no-reproduce", "--python-drones", "3", "--python-runs", "10", "--network-drones", "3", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    doc = json.loads(out)
    assert doc["rates"][0]["drones"] == 3 and doc["machine"]["cores"] >= 1
    assert {r["planner"] for r in doc["python_planners"]} == {"coverage", "NumpyCoverage", "BatchCoverage"}
    assert [(r["planner"], r["drones"]) for r in doc["network"]] == [("coverage", 3), ("connectivity", 3)]


def test_bench_bad_list_is_a_clear_error(capsys):
    assert main(["bench", "--drones", "six"]) == 2
    assert "--drones" in capsys.readouterr().err
