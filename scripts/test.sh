#!/usr/bin/env bash
# Runs every test of dpcrane: Rust (unit, integration, doc), Python (pytest), and a short
# benchmark profile (compiles and runs every criterion bench once, quickly).
# Installs what it needs: a Python venv in .venv with maturin, numpy, pytest, matplotlib.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

echo "== cargo fmt --check"
cargo fmt --all -- --check

echo "== cargo clippy (warnings are errors)"
cargo clippy --workspace --all-targets --release -- -D warnings

echo "== cargo test (release)"
cargo test --workspace --release

echo "== benches (quick profile)"
if ls benches/*.rs >/dev/null 2>&1; then
  DPCRANE_BENCH_QUICK=1 cargo bench --quiet
fi

echo "== python venv"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet "maturin>=1.5,<2" numpy pytest matplotlib pandas "dask[distributed]"
(cd crates/dpcrane-py && VIRTUAL_ENV="$root/.venv" PATH="$root/.venv/bin:$PATH" \
  "$root/.venv/bin/maturin" develop --release --quiet)

echo "== pytest"
MPLBACKEND=Agg .venv/bin/python -m pytest -q tests/python

echo "== all tests passed"
