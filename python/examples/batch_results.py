"""A batch with progress, then its results as a DataFrame with one column per variant axis."""
import tempfile
from pathlib import Path

import sortie

root = Path(__file__).resolve().parents[2]
with tempfile.TemporaryDirectory() as out:
    df = sortie.batch(
        root / "scenarios/experiments/engine_smoke.ron",
        Path(out) / "smoke",
        jobs=2,
        progress=lambda done, total, failed: print(f"\r{done}/{total} runs, {failed} failed", end=""),
        extra_args=["--set", "end.max_ticks=100"],
    )
print()
print(df.groupby(["scenario_name", "speed"])["path_length"].mean().unstack())
print("units:", df.attrs["units"]["path_length"])
