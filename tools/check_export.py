#!/usr/bin/env python3
"""Checks `sortie export` against the batch's own results.jsonl, with the tools a researcher
would use: pandas reads runs.csv and uavs.csv with no options, sqlite3 queries the database.
Every run must appear once in each, with the same status and the same metric values.

Usage: check_export.py RESULTS_DIR EXPORT_DIR.  Exit 0: all agree; 1: a mismatch (printed).
"""

import json
import math
import sqlite3
import sys
from pathlib import Path

import pandas as pd


def close(a, b):
    if a is None or (isinstance(a, float) and math.isnan(a)):
        return b is None or (isinstance(b, float) and math.isnan(b))
    return b is not None and not (isinstance(b, float) and math.isnan(b)) and abs(a - b) <= 1e-9 * max(1.0, abs(a))


def main():
    results, export = Path(sys.argv[1]), Path(sys.argv[2])
    lines = [json.loads(l) for l in (results / "results.jsonl").read_text().splitlines() if l.strip()]
    failures = []
    key = lambda r: (r["scenario"], r["variant"], int(r["seed"]))
    by_key = {key(l): l for l in lines}

    runs = pd.read_csv(export / "runs.csv")
    if len(runs) != len(by_key):
        failures.append(f"runs.csv has {len(runs)} rows for {len(by_key)} runs")
    for _, row in runs.iterrows():
        line = by_key.get((row["scenario"], row["variant"], int(row["seed"])))
        if line is None:
            failures.append(f"runs.csv row {row['scenario']} {row['variant']} {row['seed']} is no run")
            continue
        if row["status"] != line["status"]:
            failures.append(f"status differs for {key(line)}")
        # Whose failure it was: the line's own field (older lines: none, and a failed
        # invalid-override run is the run's).
        want = line.get("failure") or ("" if line["status"] == "ok" else "run")
        got = row["failure"] if isinstance(row["failure"], str) else ""
        if got != want:
            failures.append(f"runs.csv failure {got!r} != {want!r} for {key(line)}")
        # One column per variant axis, holding the value of the run's label.
        for part in [p for p in line["variant"].split(",") if "=" in p]:
            axis, value = part.split("=", 1)
            column = axis if axis in runs.columns else "axis." + axis
            if column not in runs.columns or str(row[column]) != value and not close(float(value), float(row[column])):
                failures.append(f"runs.csv {key(line)}: axis {axis} = {value}, column {column!r} has {row.get(column)!r}")
        for metric, value in line["metrics"].items():
            got = row[metric]
            if not close(value, None if pd.isna(got) else float(got)):
                failures.append(f"runs.csv {key(line)} {metric}: {got} != {value}")

    uavs = pd.read_csv(export / "uavs.csv")
    expected_uavs = sum(len((l.get("report") or {}).get("uavs", [])) for l in lines)
    if len(uavs) != expected_uavs:
        failures.append(f"uavs.csv has {len(uavs)} rows for {expected_uavs} UAV runs")
    for _, row in uavs.iterrows():
        line = by_key[(row["scenario"], row["variant"], int(row["seed"]))]
        uav = next(u for u in line["report"]["uavs"] if u["id"] == row["uav_id"])
        if not close(uav["path_length"], float(row["path_length"])):
            failures.append(f"uavs.csv path_length differs for {key(line)} UAV {row['uav_id']}")
        for pm in line["report"]["planner_metrics"]:
            if pm["uav_id"] == row["uav_id"] and not close(pm["value"], float(row["pm." + pm["name"]])):
                failures.append(f"uavs.csv pm.{pm['name']} differs for {key(line)}")

    db = sqlite3.connect(export / "results.sqlite")
    (n_runs,) = db.execute("SELECT count(*) FROM runs").fetchone()
    if n_runs != len(by_key):
        failures.append(f"the database has {n_runs} runs for {len(by_key)}")
    (n_failed,) = db.execute("SELECT count(*) FROM runs WHERE failure = 'run'").fetchone()
    want_failed = sum(1 for l in lines if l["status"] != "ok")
    if n_failed != want_failed:
        failures.append(f"the database has {n_failed} run failures for {want_failed}")
    for scenario, variant, seed, metric, value in db.execute(
        "SELECT r.scenario, r.variant, r.seed, m.metric, m.value FROM runs r JOIN run_metrics m USING (run_id)"
    ):
        line = by_key.get((scenario, variant, seed))
        if line is None or not close(line["metrics"].get(metric), value):
            failures.append(f"database {scenario} {variant} {seed} {metric}: {value}")
    columns = {c[1] for c in db.execute("PRAGMA table_info(runs)")}
    for line in lines:
        for part in [p for p in line["variant"].split(",") if "=" in p]:
            axis, value = part.split("=", 1)
            if axis not in columns:
                failures.append(f"the database's runs table has no column for axis {axis}")
                continue
            (got,) = db.execute(
                f'SELECT "{axis}" FROM runs WHERE scenario = ? AND variant = ? AND seed = ?',
                (line["scenario"], line["variant"], line["seed"]),
            ).fetchone()
            if str(got) != value and not (isinstance(got, float) and close(float(value), got)):
                failures.append(f"database {key(line)}: axis {axis} = {value}, column has {got!r}")
    (n_uavs,) = db.execute("SELECT count(*) FROM uavs").fetchone()
    if n_uavs != expected_uavs:
        failures.append(f"the database has {n_uavs} UAV rows for {expected_uavs}")
    curves = sum(len(c["values"]) for l in lines for c in l.get("curves", []))
    (n_curve,) = db.execute("SELECT count(*) FROM curves").fetchone()
    if n_curve != curves:
        failures.append(f"the database has {n_curve} curve points for {curves}")
    (name,) = db.execute("SELECT name FROM experiment").fetchone()
    if name != lines[0]["experiment"]:
        failures.append(f"experiment name {name} != {lines[0]['experiment']}")

    for f in failures[:20]:
        print(f)
    print(f"{len(by_key)} runs, {expected_uavs} UAV rows, {curves} curve points checked; {len(failures)} mismatches")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
