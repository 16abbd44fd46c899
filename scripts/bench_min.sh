#!/usr/bin/env bash
# Compare criterion bench binaries on a noisy machine: each round runs every binary
# in turn (alternating, so slow phases of a shared VM hit them alike) and prints,
# per benchmark, the fastest, the 10th-percentile and the median time per
# iteration over criterion's samples. The minimum is the figure that noise cannot
# lower; quote it beside the median.
#
#   cargo bench -p roadwear --bench roadwear --no-run   # prints the binary's path
#   scripts/bench_min.sh 'run_1km_80kmh$' 3 /tmp/base-target/release/deps/roadwear-HASH target/release/deps/roadwear-HASH
set -euo pipefail
if [ $# -lt 3 ]; then
    echo "usage: $0 REGEX ROUNDS BENCH_BINARY..." >&2
    exit 2
fi
regex=$1 rounds=$2
shift 2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for round in $(seq "$rounds"); do
    for bin in "$@"; do
        bin=$(realpath "$bin")
        rm -rf "$work/c" && mkdir -p "$work/c"
        (cd "$work/c" && CRITERION_HOME="$work/c" "$bin" --bench "$regex" \
            --measurement-time 3 --warm-up-time 1 --noplot >/dev/null 2>&1)
        find "$work/c" -path '*/new/sample.json' | sort | while read -r f; do
            python3 - "$f" "$round" "$bin" "$work/c" <<'PY'
import json, sys
f, rnd, binary, root = sys.argv[1:]
s = json.load(open(f))
v = sorted(t / i for t, i in zip(s["times"], s["iters"]))
name = f[len(root) + 1:].rsplit("/new/", 1)[0]
print(f"round {rnd}  {binary.rsplit('/', 3)[-4] if binary.count('/') > 3 else binary}  {name}:"
      f"  min {v[0] / 1e6:.3f} ms  p10 {v[len(v) // 10] / 1e6:.3f} ms  median {v[len(v) // 2] / 1e6:.3f} ms")
PY
        done
    done
done
