"""The binc Python API: configurations, runs, errors, sweeps, and the same
bytes as the command line. Run with `pytest python/tests` after
`pip install ./python`; BINC_CLI names the binc executable to compare with
(default: target/release/binc, then target/debug/binc)."""

import json
import os
import subprocess
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

import binc

ROOT = Path(__file__).resolve().parents[2]
SMALL = dict(swarm__n=40, sim__duration_s=10, swarm__area_side_m=800)


def cli() -> str:
    for p in [os.environ.get("BINC_CLI"), ROOT / "target/release/binc", ROOT / "target/debug/binc"]:
        if p and Path(p).is_file():
            return str(p)
    pytest.skip("no binc executable: build it (cargo build --release) or set BINC_CLI")


def without_wall_time(path: Path) -> dict:
    s = json.loads(path.read_text())
    s.pop("wall_time_s")
    return s


def test_scenario_is_the_full_default_configuration():
    c = binc.scenario()
    for section in ["sim", "swarm", "radio", "network", "control", "output", "obstacle"]:
        assert isinstance(c[section], dict), section
    assert c["scenario"] == "straight" and c["swarm"]["n"] == 520 and c["obstacle"]["enabled"] is False
    o = binc.scenario("obstacle")
    assert o["obstacle"]["enabled"] is True and o["sim"]["duration_s"] == 1200.0
    with pytest.raises(binc.ConfigError, match="moon"):
        binc.scenario("moon")


def test_a_run_gives_its_summary_and_tables_with_the_documented_columns():
    # 20 s: the first clustering round starts at 16 s (eight HELLO periods
    # under the default hysteresis), so a shorter run has no cluster events.
    r = binc.run(binc.scenario(), network__protocol="binc", **dict(SMALL, sim__duration_s=20))
    s = r.summary
    assert s["n"] == 40 and s["protocol"] == "binc" and s["sim_time_s"] == 20.0
    assert s["overhead_kbps_per_node"]["total"] > 0
    ts = r.timeseries
    assert isinstance(ts, pd.DataFrame) and len(ts) == 21
    for col in ["time_s", "route_reachability", "clusters", "cumulative_overhead_short_kbit", "velocity_variance"]:
        assert col in ts.columns, col
    assert list(r.trajectories.columns) == [
        "time_s", "node", "x_m", "y_m", "vx_mps", "vy_mps", "head", "role", "leader", "level", "neighbours",
    ]
    assert len(r.trajectories) == 5 * 40  # snapshots at 0, 5, 10, 15 and 20 s
    assert list(r.cluster_events.columns) == ["time_s", "node", "old_role", "new_role", "old_head", "new_head"]
    assert len(r.cluster_events) > 0
    assert r.links.empty and r.config["swarm"]["n"] == 40


def test_bad_keys_and_values_raise_config_error_naming_the_key():
    cases = [
        (dict(swarm__colour="red"), "swarm.colour"),
        (dict(swarm__n=0), "swarm.n"),
        (dict(network__protocol="carrier-pigeon"), "network.protocol"),
        (dict(control__algorithm="binc", network__protocol="olsr"), "control.algorithm"),
    ]
    for overrides, key in cases:
        with pytest.raises(binc.ConfigError) as e:
            binc.run(binc.scenario(), **overrides)
        assert e.value.key == key, (overrides, e.value.key, str(e.value))
        assert key in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(binc.ConfigError) as e:
        binc.run({"swarm": {"nodes": 3}})
    assert e.value.key == "swarm.nodes"
    with pytest.raises(binc.ConfigError):
        binc.run({"swarm": {"n": None}})
    with pytest.raises(binc.ConfigError):
        binc.run([1, 2])


def test_the_same_configuration_gives_the_same_bytes_as_the_command_line(tmp_path):
    r = binc.run(binc.scenario(), network__protocol="binc", seed=3, **SMALL)
    sets = ["network.protocol=binc", "seed=3"] + [f"{k.replace('__', '.')}={v}" for k, v in SMALL.items()]
    args = [cli(), "run", "--quiet", "--out", str(tmp_path / "cli")]
    for s in sets:
        args += ["--set", s]
    subprocess.run(args, check=True, capture_output=True)
    assert without_wall_time(Path(r.directory) / "summary.json") == without_wall_time(tmp_path / "cli/summary.json")
    for f in ["timeseries.csv", "trajectories.csv", "cluster_events.csv", "config.toml"]:
        assert (Path(r.directory) / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f


def test_sweep_returns_one_tidy_frame_and_runs_in_parallel():
    base = binc.resolve(binc.scenario(), network__protocol="binc", **SMALL)
    configs = [dict(base, seed=s) for s in (1, 2, 3)]
    df = binc.sweep(configs, jobs=2)
    assert list(df["run"]) == [0, 1, 2] and list(df["seed"]) == [1, 2, 3]
    for col in ["n", "protocol", "control", "overhead_kbps_per_node.total", "final_route_reachability"]:
        assert col in df.columns, col
    # The same run, alone, gives the same figures.
    alone = binc.run(configs[1]).summary
    assert df.loc[1, "overhead_kbps_per_node.total"] == alone["overhead_kbps_per_node"]["total"]
    ts = binc.sweep(configs[:2], jobs=2, timeseries=True)
    assert list(ts.columns[:5]) == ["run", "seed", "n", "protocol", "control"] and len(ts) == 2 * 11
    with pytest.raises(binc.ConfigError, match=r"configs\[1\]"):
        binc.sweep([base, dict(base, seed=-1)])


def test_save_copies_the_run_directory(tmp_path):
    r = binc.run(binc.scenario(), **SMALL)
    out = r.save(tmp_path / "kept")
    assert sorted(os.listdir(out)) == sorted(os.listdir(r.directory))
    with pytest.raises(FileExistsError):
        r.save(tmp_path / "kept")


def test_a_run_releases_the_gil():
    done = threading.Event()

    def work():
        binc.run(binc.scenario(), swarm__n=300, sim__duration_s=60)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    time.sleep(0.05)
    n, start = 0, time.monotonic()
    while not done.is_set() and time.monotonic() - start < 60:
        n += 1
    t.join()
    assert n > 10_000, f"the main thread advanced only {n} times during the run"
