"""Run a scenario and look at its UAVs as a DataFrame; the replay is the CLI's, byte for byte."""
from pathlib import Path

import sortie

root = Path(__file__).resolve().parents[2]
run = sortie.run(sortie.Scenario.load(root / "scenarios/demo.ron"), seed=1, replay="/tmp/sortie_demo.mcap")
print(run.metrics["success"], run.metrics["path_length"])
print(run.uavs[["planner", "status", "path_length"]])
