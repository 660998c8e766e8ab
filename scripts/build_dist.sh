#!/usr/bin/env bash
# Builds what dpcrane ships for Linux x86_64 into dist/: the Python wheel (abi3, tagged
# manylinux_2_17, i.e. manylinux2014) and the `dpcrane` CLI binary, both linked against
# glibc 2.17 symbol versions, so they run on RHEL 7+, Debian 9+, Ubuntu 18.04+.
#
# zig is the linker (maturin --zig for the wheel, cargo-zigbuild for the binary); both
# come from the Python package index into a venv of their own (target/venv-dist), so the
# script needs nothing installed beyond Rust and Python 3. The build uses Cargo.toml's
# release profile (thin LTO, one codegen unit) in target/dist. At the end
# scripts/check_dist.py checks the wheel's tag and every GLIBC symbol version the
# wheel's extension and the binary need (objdump -T), and fails if one is newer than 2.17.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
venv="$root/target/venv-dist"

python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet "maturin>=1.5,<2" "ziglang>=0.13" "cargo-zigbuild>=0.19"
export PATH="$venv/bin:$PATH"
export CARGO_TARGET_DIR="$root/target/dist"

mkdir -p dist
rm -f dist/dpcrane-*.whl dist/dpcrane
(cd crates/dpcrane-py &&
  maturin build --release --quiet --zig --compatibility manylinux2014 \
    --target x86_64-unknown-linux-gnu --out "$root/dist")
cargo zigbuild --release --quiet -p dpcrane-cli --target x86_64-unknown-linux-gnu.2.17
cp "$CARGO_TARGET_DIR/x86_64-unknown-linux-gnu/release/dpcrane" dist/dpcrane

"$venv/bin/python" scripts/check_dist.py dist
