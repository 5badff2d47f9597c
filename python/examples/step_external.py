"""Fly UAV 1 from Python while the others fly their own planners; the replay verifies alone."""
import math
from pathlib import Path

import sortie

root = Path(__file__).resolve().parents[2]
scenario = sortie.Scenario.load(root / "scenarios/demo.ron").with_overrides({"uavs[0].planner": "External"})
sim = sortie.Sim(scenario, seed=1)
obs = sim.reset()
done = False
while not done:
    me = next(o for o in obs if o["id"] == 1)
    gx, gy = me["goal"]
    error = math.atan2(gy - me["y"], gx - me["x"]) - me["heading"]
    error = math.atan2(math.sin(error), math.cos(error))
    done = sim.step({1: (30.0, max(-0.6, min(0.6, 2.0 * error)))})
    obs = sim.observe()
run = sim.finish("/tmp/sortie_external.mcap")
print(run.uavs[["planner", "status", "arrival_time_s"]])
print(sortie.Replay("/tmp/sortie_external.mcap").verify())
