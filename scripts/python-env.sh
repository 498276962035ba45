#!/usr/bin/env bash
# Makes (or refreshes) the Python test environment python/.venv (git-ignored): the package's
# dependencies, pytest, pandas, DuckDB and matplotlib from PyPI, then the raps package itself (the
# wheel that `pip install ./python` builds). Run it again after changing the library or
# python/; `cargo test --release` then runs python/tests through tests/it/python.rs.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x python/.venv/bin/python ]; then
    "$PY" -m venv python/.venv
fi
python/.venv/bin/pip install --quiet --upgrade pip
# The package's dependencies, its build backend and the test and example tools.
python/.venv/bin/pip install --quiet "maturin>=1.9,<2" "pyarrow>=14" "polars>=1.0" "numpy>=1.22" \
    pytest pandas duckdb matplotlib
# The package, rebuilt every time (the extension follows the library's source): the wheel
# `pip install ./python` builds, made by `maturin build` so that it shares the workspace's
# target folder (and the library already built there) instead of maturin's own.
WHEELS=$(mktemp -d)
trap 'rm -rf "$WHEELS"' EXIT
python/.venv/bin/maturin build --release -m python/Cargo.toml \
    -i python/.venv/bin/python --out "$WHEELS"
python/.venv/bin/pip install --quiet --force-reinstall --no-deps "$WHEELS"/raps-*.whl
python/.venv/bin/python -c "import raps; print('raps', raps.__file__)"
