"""A replay's recorded state as numpy arrays (through the same checks as `sortie verify`)."""
from pathlib import Path

import sortie

root = Path(__file__).resolve().parents[2]
sortie.run(sortie.Scenario.load(root / "scenarios/demo.ron"), seed=2, replay="/tmp/sortie_demo2.mcap")
r = sortie.Replay("/tmp/sortie_demo2.mcap")
print(r)
print("poses", r.poses.shape, "(recorded ticks x UAVs x [x, y, heading])")
print("final positions:", r.poses[-1, :, :2].round(1).tolist())
print("events:", [(e["tick"], e["uav_id"], e["kind"]) for e in r.events])
print("verifies:", r.verify())
