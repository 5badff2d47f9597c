"""Variants by field path (the paths of experiments and `sortie run --set`)."""
from pathlib import Path

import sortie

root = Path(__file__).resolve().parents[2]
base = sortie.Scenario.load(root / "scenarios/demo.ron")
for speed in (15, 20, 30):
    run = sortie.run(base.with_overrides({"uavs[*].planner.Direct.cruise_speed": speed}), seed=1)
    print(speed, round(run.metrics["arrival_time_s"], 2))
try:
    base.with_overrides({"uavs[*].planner.Direct.cruise_sped": 30})
except sortie.ScenarioError as e:
    print("refused:", str(e)[:90])
