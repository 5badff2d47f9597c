#!/usr/bin/env bash
# The Python package's tests: builds `sortie` from python/ into a venv under target/ (pip
# install ./python: maturin compiles the PyO3 crate in release, sharing target/ with cargo),
# then runs python/tests with the release CLI beside it (the tests compare the package's
# replays with the CLI's, byte for byte). Needs python3 with venv, and PyPI the first time.
# pytest exits non-zero when a test fails and 5 when it collected none: either fails this.
set -euo pipefail
cd "$(dirname "$0")/.."

venv=target/python-venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install -q -r python/requirements-test.txt
"$venv/bin/python" -m pip install -q --force-reinstall --no-deps ./python
cargo build --release --locked --bin sortie
SORTIE_BIN="$PWD/target/release/sortie" "$venv/bin/python" -m pytest python/tests -q -p no:cacheprovider
# The examples are part of the documentation: each must run.
for example in python/examples/*.py; do
    SORTIE_BIN="$PWD/target/release/sortie" "$venv/bin/python" "$example" >/dev/null
done
