"""The `sortie` package against the CLI: the same bytes, the same errors, the same results.

The CLI binary is $SORTIE_BIN (tools/python_check.sh sets it to target/release/sortie).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import sortie

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scenarios" / "demo.ron"
SMOKE = ROOT / "scenarios" / "experiments" / "engine_smoke.ron"


def cli(*args: str) -> subprocess.CompletedProcess:
    exe = os.environ.get("SORTIE_BIN", str(ROOT / "target" / "release" / "sortie"))
    return subprocess.run([exe, *args], cwd=ROOT, capture_output=True, text=True)


def external_demo() -> sortie.Scenario:
    """The demo with UAV 1 flown from Python."""
    return sortie.Scenario.load(DEMO).with_overrides({"uavs[0].planner": {"External": {"speed": 20.0}}})


def test_run_writes_the_cli_replay_byte_for_byte(tmp_path):
    ours = tmp_path / "py.mcap"
    run = sortie.run(sortie.Scenario.load(DEMO), seed=1, replay=ours)
    theirs = tmp_path / "cli.mcap"
    out = cli("run", str(DEMO), "--seed", "1", "--out", str(theirs), "-q")
    assert out.returncode == 0, out.stderr
    assert ours.read_bytes() == theirs.read_bytes()
    assert run.metrics["success"] == 1.0
    assert list(run.uavs.index) == [1, 2, 3] and set(run.uavs["status"]) == {"arrived"}
    assert [e["kind"] for e in run.events].count("arrived") == 3


def test_overrides_use_the_experiment_paths_and_a_typo_is_a_located_error():
    base = sortie.Scenario.load(DEMO)
    fast = base.with_overrides({"uavs[*].planner.Direct.cruise_speed": 30})
    assert "cruise_speed: 30" in fast.text
    assert sortie.run(fast, seed=1).metrics["arrival_time_s"] < sortie.run(base, seed=1).metrics["arrival_time_s"]
    with pytest.raises(sortie.ScenarioError, match="did you mean `cruise_speed`"):
        base.with_overrides({"uavs[*].planner.Direct.cruise_sped": 30})
    with pytest.raises(sortie.ScenarioError, match="expected a number > 0"):
        base.with_overrides({"uavs[*].planner.Direct.cruise_speed": -1})
    broken = DEMO.read_text().replace("cruise_speed", "cruise_sped", 1)
    with pytest.raises(sortie.ScenarioError) as e:
        sortie.Scenario.from_str(broken, "broken.ron")
    assert "broken.ron:" in str(e.value)
    base.check()


def test_load_results_has_one_column_per_variant_axis(tmp_path):
    seen = []
    df = sortie.batch(
        SMOKE,
        tmp_path / "out",
        jobs=1,
        progress=lambda done, total, failed: seen.append((done, total)),
        sortie_binary=os.environ.get("SORTIE_BIN", ROOT / "target" / "release" / "sortie"),
        extra_args=["--set", "end.max_ticks=50"],
    )
    assert len(df) == 60 and seen and seen[-1] == (60, 60)
    assert sorted(df["speed"].unique()) == [20.0, 30.0], "the axis `speed` is its own numeric column"
    assert df.attrs["axes"] == ["speed"]
    assert df.attrs["units"]["path_length"] == "m"
    assert (df["sim_time_s"] <= 5.0 + 1e-9).all()
    out = cli("export", str(tmp_path / "out"), "--out", str(tmp_path / "export"))
    assert out.returncode == 0, out.stderr
    import pandas as pd
    import sqlite3

    csv = pd.read_csv(tmp_path / "export" / "runs.csv")
    assert "speed" in csv.columns and sorted(csv["speed"].unique()) == [20.0, 30.0], "runs.csv has the same axis column"
    with sqlite3.connect(tmp_path / "export" / "results.sqlite") as db:
        assert sorted(v for (v,) in db.execute("SELECT DISTINCT speed FROM runs")) == [20.0, 30.0]


def test_replay_arrays_match_what_the_official_reader_sees(tmp_path):
    from mcap.reader import make_reader

    path = tmp_path / "demo.mcap"
    sortie.run(sortie.Scenario.load(DEMO), seed=3, replay=path)
    r = sortie.Replay(path)
    with open(path, "rb") as f:
        reader = make_reader(f)
        states = [m.log_time for _, _, m in reader.iter_messages(topics=["/sortie/state"])]
        summary = reader.get_summary()
        assert summary is not None
        topics = {c.topic for c in summary.channels.values()}
    assert r.seed == 3 and "name: \"demo\"" in r.scenario
    assert set(r.channels) == topics
    assert r.poses.shape == (len(states), 3, 3) and r.controls.shape == (len(states), 3, 2)
    assert [t for t, _ in r.messages("/sortie/state")] == states
    assert np.isfinite(r.poses).all()
    start = sortie.Scenario.load(DEMO).to_dict()["uavs"][0]["start"]
    assert r.poses[0, 0, 0] == pytest.approx(start["x"]) and r.poses[0, 0, 1] == pytest.approx(start["y"])
    assert r.metrics is not None and r.metrics["seed"] == 3
    assert r.verify()[0]


def test_special_files_are_refused_not_read(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(sortie.ScenarioError, match="FIFO"):
        sortie.Scenario.load(fifo)
    with pytest.raises(sortie.ReplayError, match="FIFO"):
        sortie.Replay(fifo)
    (tmp_path / "out").mkdir()
    os.mkfifo(tmp_path / "out" / "results.jsonl")
    with pytest.raises(ValueError, match="not a regular file"):
        sortie.load_results(tmp_path / "out")


def test_a_broken_replay_is_refused(tmp_path):
    path = tmp_path / "demo.mcap"
    sortie.run(sortie.Scenario.load(DEMO), seed=1, replay=path)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(sortie.ReplayError):
        sortie.Replay(path)


def fly(seed: int, turn: float, replay: Path) -> sortie.Run:
    sim = sortie.Sim(external_demo(), seed=seed)
    obs = sim.reset()
    assert [o["id"] for o in obs] == [1, 2, 3]
    while not sim.step({1: (25.0, turn if sim.tick < 40 else 0.0)}):
        pass
    return sim.finish(replay)


def test_stepping_is_deterministic_and_verifies_without_python(tmp_path):
    a, b, c = tmp_path / "a.mcap", tmp_path / "b.mcap", tmp_path / "c.mcap"
    fly(7, 0.05, a)
    fly(7, 0.05, b)
    fly(7, -0.05, c)
    assert a.read_bytes() == b.read_bytes(), "the same actions give the same bytes"
    assert a.read_bytes() != c.read_bytes(), "other actions, other bytes"
    out = cli("verify", str(a))
    assert out.returncode == 0, out.stdout + out.stderr
    commands = sortie.Replay(a).external_commands
    assert commands[0]["commands"][0] == {"uav": 1, "speed": 25.0, "turn_rate": 0.05}
    assert sortie.Replay(a).verify()[0]


def test_observations_carry_sensors_and_radio():
    sim = sortie.Sim(external_demo(), seed=1)
    sim.reset()
    for _ in range(5):
        sim.step({1: (20.0, 0.0)})
    obs = {o["id"]: o for o in sim.observe()}
    assert obs[1]["speed"] == 20.0 and obs[1]["status"] == "flying"
    assert all(set(o) >= {"x", "y", "heading", "goal", "detections", "neighbours"} for o in obs.values())
    with pytest.raises(ValueError):
        sim.step({1: (float("nan"), 0.0)})
    with pytest.raises(ValueError, match="not flown by External"):
        sim.step({2: (20.0, 0.0)})


def test_gymnasium_and_pettingzoo_checkers_pass():
    from gymnasium.utils.env_checker import check_env
    from pettingzoo.test import parallel_api_test

    from sortie.envs import SortieEnv, SortieParallelEnv

    env = SortieEnv(str(DEMO))
    check_env(env, skip_render_check=True)
    obs1, _ = env.reset(seed=5)
    obs2, _ = env.reset(seed=5)
    assert np.array_equal(obs1, obs2)
    parallel_api_test(SortieParallelEnv(str(DEMO)), num_cycles=300)


def test_an_episode_rewards_progress_and_ends():
    from sortie.envs import ARRIVAL_REWARD, SortieEnv

    env = SortieEnv(str(DEMO), uav=1)
    obs, _ = env.reset(seed=1)
    total, steps = 0.0, 0
    terminated = truncated = False
    while not (terminated or truncated):
        dx, dy = obs[0], obs[1]
        heading = np.arctan2(obs[3], obs[2])
        error = (np.arctan2(dy, dx) - heading + np.pi) % (2 * np.pi) - np.pi
        obs, reward, terminated, truncated, info = env.step(np.array([40.0, np.clip(2 * error, -0.6, 0.6)], dtype=np.float32))
        total += reward
        steps += 1
    assert terminated and info["status"] == "arrived", info
    assert total > ARRIVAL_REWARD, "progress plus the arrival bonus"
