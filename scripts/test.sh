#!/usr/bin/env bash
# Runs every test of dpcrane: Rust (unit, integration, doc), Python (pytest), and a short
# benchmark profile (compiles and runs every criterion bench once, quickly).
# Installs what it needs: a fresh Python venv in .venv with maturin, the dpcrane wheel built
# by `maturin build --release` (abi3: tagged cp39-abi3) and its [plot] and [distributed]
# extras, pytest, pandas and mypy (for the stub test); pytest runs against that installed
# wheel.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

# Every build of this script (tests, the quick benches, the test wheel) uses the release
# profile without link-time optimization and with 16 codegen units: the same IEEE
# operations (Rust neither contracts nor reassociates floating point; the fused
# multiply-adds are explicit), so the same bits, at a fraction of the link time of the
# ~20 test binaries. Cargo.toml's release profile (thin LTO, one codegen unit) is the one
# for shipped binaries, wheels and benchmark numbers.
export CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16

echo "== cargo fmt --check"
cargo fmt --all -- --check

echo "== cargo clippy (warnings are errors)"
cargo clippy --workspace --all-targets --release -- -D warnings

echo "== cargo doc (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet

echo "== cargo test (release)"
cargo test --workspace --release

echo "== benches (quick profile)"
if ls benches/*.rs >/dev/null 2>&1; then
  DPCRANE_BENCH_QUICK=1 cargo bench --quiet
fi

echo "== python wheel (maturin build --release)"
# A fresh venv every run: nothing left over from an earlier run (or from an editable
# `maturin develop`) can stand in for what the wheel ships.
python3 -m venv --clear .venv
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet "maturin>=1.5,<2"
wheels="$root/target/wheels"
rm -f "$wheels"/dpcrane-*.whl
(cd crates/dpcrane-py && "$root/.venv/bin/maturin" build --release --quiet --out "$wheels")
wheel=$(ls "$wheels"/dpcrane-*.whl)
echo "wheel: $(basename "$wheel")"
tags=$(.venv/bin/python -c '
import sys, zipfile
with zipfile.ZipFile(sys.argv[1]) as z:
    name = next(n for n in z.namelist() if n.endswith(".dist-info/WHEEL"))
    print(" ".join(l.split(":", 1)[1].strip() for l in z.read(name).decode().splitlines()
                   if l.startswith("Tag:")))' "$wheel")
echo "wheel tags: $tags"
case " $tags " in
  *" cp39-abi3-"*) ;;
  *) echo "the wheel is not tagged cp39-abi3 (pyo3 feature abi3-py39)" >&2; exit 1 ;;
esac

echo "== python venv with the installed wheel"
.venv/bin/python -m pip install --quiet "$wheel[plot,distributed]" pytest pandas mypy scipy

echo "== pytest (against the installed wheel, not the source tree)"
DPCRANE_TEST_INSTALLED=1 MPLBACKEND=Agg .venv/bin/python -m pytest -q tests/python

echo "== the same wheel on CPython 3.9, the oldest the abi3 wheel supports (when present)"
py39=""
for c in "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.9*/bin/python3.9 "$(command -v python3.9 || true)"; do
  # A pyenv shim may exist without the version behind it: take one that runs as 3.9.
  if [ -x "$c" ] && "$c" -c 'import sys; assert sys.version_info[:2] == (3, 9)' 2>/dev/null; then
    py39=$c
    break
  fi
done
if [ -n "$py39" ]; then
  "$py39" -m venv --clear target/venv-py39
  target/venv-py39/bin/python -m pip install --quiet "$wheel"
  .venv/bin/python scripts/wheel_smoke.py > target/wheel-smoke.txt
  target/venv-py39/bin/python scripts/wheel_smoke.py > target/wheel-smoke-py39.txt
  cat target/wheel-smoke-py39.txt
  # Identical results on both Pythons (the first line names the version).
  diff <(tail -n +2 target/wheel-smoke.txt) <(tail -n +2 target/wheel-smoke-py39.txt)
else
  echo "no CPython 3.9 found: skipped"
fi

echo "== all tests passed"
