#!/usr/bin/env bash
# sortie's population optimisers against mealpy 3.0.3 (the peer the issue names), side by
# side: WOA, HHO, PSO and GWO on Sphere (f1), Ackley (f7) and Rastrigin (f9), D = 30,
# population 50, 500 iterations, RUNS runs each, one thread. Installs mealpy into
# target/mealpy-venv itself, builds sortie in release, prints one table: median wall time per
# run and mean final value for both, and sortie's speed-up.
#
# Usage: tools/mealpy_compare.sh [RUNS]      (default 5)
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-5}"
venv=target/mealpy-venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet -r tools/requirements-mealpy.txt
fi
cargo build --release --quiet
out=target/mealpy-compare
rm -rf "$out"
./target/release/sortie benchmark-functions --iterations 500 --runs "$runs" --dimensions 30 \
    --population 50 --functions f1,f7,f9 --optimisers woa,hho,pso,gwo --jobs 1 --out "$out" >/dev/null
"$venv/bin/python" tools/mealpy_compare.py "$out/results.csv" --runs "$runs"
