#!/usr/bin/env python3
"""Rewrites the measured table of docs/benchmarks.md from criterion's results (issue 38).

Usage: tools/bench_table.py [--since FILE] [CRITERION_DIR] [DOC]
       (defaults: target/criterion, docs/benchmarks.md; --since: only results newer than FILE,
       so benchmarks renamed or removed since an older `cargo bench` are left out)

Reads every benchmark's latest estimates (CRITERION_DIR/**/new/{benchmark,estimates}.json,
written by `cargo bench`) and replaces the text between the markers
`<!-- bench-table:start -->` and `<!-- bench-table:end -->` in DOC (appending a section with
them when they are missing) by one row per benchmark: its id, median and mean with the 95 %
interval, throughput where the benchmark declares one, and the commit it was measured on.
`tools/bench_table.sh` runs `cargo bench` first.
"""
import json
import subprocess
import sys
from pathlib import Path

START, END = "<!-- bench-table:start -->", "<!-- bench-table:end -->"


def human_time(ns: float) -> str:
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


def human_rate(per_s: float, unit: str) -> str:
    for prefix, scale in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if per_s >= scale:
            return f"{per_s / scale:.3g} {prefix}{unit}/s"
    return f"{per_s:.3g} {unit}/s"


def rows(criterion: Path, since: float):
    out = []
    for bench in sorted(criterion.glob("**/new/benchmark.json")):
        estimates = bench.with_name("estimates.json")
        if not estimates.is_file() or estimates.stat().st_mtime < since:
            continue
        b = json.loads(bench.read_text())
        e = json.loads(estimates.read_text())
        median = e["median"]["point_estimate"]
        mean = e["mean"]
        ci = mean["confidence_interval"]
        rate = "—"
        throughput = b.get("throughput") or {}
        for kind, unit in (("Elements", "elem"), ("Bytes", "B")):
            if kind in throughput and median > 0:
                rate = human_rate(throughput[kind] / (median * 1e-9), unit)
        out.append(
            f"| `{b['full_id']}` | {human_time(median)} | {human_time(mean['point_estimate'])} "
            f"[{human_time(ci['lower_bound'])}, {human_time(ci['upper_bound'])}] | {rate} |"
        )
    return out


def main() -> int:
    args = sys.argv[1:]
    since = 0.0
    if args[:1] == ["--since"]:
        if len(args) < 2 or not Path(args[1]).is_file():
            print("error: --since needs an existing file", file=sys.stderr)
            return 2
        since = Path(args[1]).stat().st_mtime
        args = args[2:]
    criterion = Path(args[0] if args else "target/criterion")
    doc = Path(args[1] if len(args) > 1 else "docs/benchmarks.md")
    found = rows(criterion, since)
    if not found:
        print(f"error: no criterion results under {criterion} (run `cargo bench` first)", file=sys.stderr)
        return 2
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    table = "\n".join(
        [
            START,
            f"Latest `cargo bench` results (criterion; this machine; commit {commit or 'unknown'}), written by",
            "`tools/bench_table.sh` (which runs the benchmarks, then `tools/bench_table.py`):",
            "",
            "| benchmark | median | mean [95 % CI] | throughput |",
            "| --- | ---: | ---: | ---: |",
            *found,
            END,
        ]
    )
    text = doc.read_text()
    if START in text and END in text:
        head, rest = text.split(START, 1)
        _, tail = rest.split(END, 1)
        text = head + table + tail
    else:
        text = text.rstrip("\n") + "\n\n## Latest measurements\n\n" + table + "\n"
    doc.write_text(text)
    print(f"{doc}: {len(found)} benchmarks")
    return 0


if __name__ == "__main__":
    sys.exit(main())
