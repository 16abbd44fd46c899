#!/usr/bin/env bash
# The Python package (crates/roadwear-py): a fresh venv in /tmp with maturin,
# pytest and numpy (pandas and polars too when they install: the DataFrame tests
# skip without them), lints the crate, builds and installs it, runs its pytest
# tests against the workspace's `roadwear` binary, and removes the venv.
# Needs only Rust, CPython ≥ 3.9 with venv and pip, and the package registries.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
target="${CARGO_TARGET_DIR:-$root/target}"
manifest=crates/roadwear-py/Cargo.toml
python="${PYTHON:-python3}"

venv=$(mktemp -d /tmp/roadwear-py.XXXXXX)
trap 'rm -rf "$venv"' EXIT
"$python" -m venv "$venv"
py="$venv/bin/python"
# The build backend runs `maturin` by name: the venv's programs first.
export PATH="$venv/bin:$PATH"
pip=("$py" -m pip install -q --disable-pip-version-check --no-cache-dir)
"${pip[@]}" maturin pytest numpy
"${pip[@]}" pandas polars || echo "python suite: pandas/polars did not install; their DataFrame tests are skipped"

echo "-- lints of $manifest"
cargo fmt --manifest-path "$manifest" --check
CARGO_TARGET_DIR="$target/py" cargo clippy -q --locked --manifest-path "$manifest" --all-targets -- -D warnings

echo "-- build and install the package"
# The CLI binary the comparison tests run (`cargo test --workspace` built it already).
cargo build -q --locked -p roadwear-cli
export ROADWEAR_BIN="$target/debug/roadwear"
CARGO_TARGET_DIR="$target/py" MATURIN_PEP517_ARGS="--locked" \
    "${pip[@]}" --no-build-isolation ./crates/roadwear-py

echo "-- pytest"
cd "$venv"
"$py" -m pytest -q -p no:cacheprovider "$root/crates/roadwear-py/tests"
