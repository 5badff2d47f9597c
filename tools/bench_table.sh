#!/usr/bin/env bash
# Runs the criterion benchmarks (every one, or the `--bench` names given) and rewrites the
# measured table of docs/benchmarks.md from their results (tools/bench_table.py).
#   tools/bench_table.sh                 # all of benches/
#   tools/bench_table.sh mpc_step        # only these
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p target/criterion
stamp=target/criterion/.bench_table_stamp
touch "$stamp"
if [ "$#" -eq 0 ]; then
    cargo bench --benches
else
    for b in "$@"; do cargo bench --bench "$b"; done
fi
python3 tools/bench_table.py --since "$stamp" target/criterion docs/benchmarks.md
