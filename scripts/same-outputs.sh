#!/usr/bin/env bash
# Check that a refactoring changed no output byte: run the main commands with the
# release binary of BASE (a git revision, default origin/main or HEAD~1) and of the
# work tree, and compare every file. `elapsed_s` lines (wall-clock time) are left out.
#
#   scripts/same-outputs.sh [BASE]
#
# Two release builds (minutes on a small machine); not part of CI. With
# CARGO_TARGET_DIR set, the work tree builds there and BASE in "$CARGO_TARGET_DIR-base".
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:-HEAD~1}
work=$(mktemp -d)
trap 'git worktree remove --force "$work/base-tree" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT

git worktree add -q --detach "$work/base-tree" "$base"
base_target=${CARGO_TARGET_DIR:+$CARGO_TARGET_DIR-base}
base_target=${base_target:-$work/base-tree/target}
work_target=${CARGO_TARGET_DIR:-target}
echo "== building $base"
(cd "$work/base-tree" && CARGO_TARGET_DIR="$base_target" cargo build --release -q -p roadwear-cli)
echo "== building the work tree"
cargo build --release -q -p roadwear-cli

golden=crates/roadwear/tests/data/golden/road_iri2_seed3.csv
run_all() { # BIN OUT
    local bin=$1 out=$2
    # A binary with plain CSV tables (a .csv.meta.json sidecar) writes the old
    # files, `#` preamble and all, with --csv-comments: compare those, so a base
    # from before the sidecars compares too.
    local t=()
    if "$bin" simulate --help | grep -q -- --csv-comments; then t=(--csv-comments); fi
    mkdir -p "$out"
    "$bin" paper "${t[@]}" --out "$out/paper" >"$out/paper.stdout"
    "$bin" paper "${t[@]}" --realizations 10 --out "$out/paper10" >"$out/paper10.stdout"
    "$bin" simulate "${t[@]}" --road "$golden" --section 100:1100 --speed 80 --crossfall 2 --out "$out/sim" >"$out/sim.stdout"
    "$bin" road generate --iri 2.5 --seed 3 --out "$out/road.csv" >"$out/generate.stdout"
    "$bin" road analyze "$out/road.csv" --json >"$out/analyze.json"
    "$bin" road analyze "$golden" >"$out/analyze.txt"
    "$bin" sweep "${t[@]}" examples/study.toml --out "$out/sweep" >"$out/sweep.stdout"
}
run_all "$base_target/release/roadwear" "$work/a"
run_all "$work_target/release/roadwear" "$work/b"
# Wall-clock times and the output folder's own name differ by construction.
for d in a b; do
    find "$work/$d" -type f \( -name '*.json' -o -name '*.stdout' -o -name '*.md' -o -name '*.csv' -o -name '*.txt' \) \
        -exec sed -i -E '/elapsed_s|"elapsed"| in [0-9.]+ s /d; s#'"$work"'/[ab]#OUT#g' {} +
done
if diff -r "$work/a" "$work/b"; then
    echo "same outputs: every file of $base and the work tree is identical"
else
    echo "outputs differ (above)" >&2
    exit 1
fi
