#!/usr/bin/env bash
# The test suites beyond `cargo test`: every scripts/suites/*.sh (Python bindings,
# the one-node Slurm cluster, the browser), each of which installs what it needs
# and stops what it starts. The second half of the README's test command.
set -euo pipefail
cd "$(dirname "$0")/.."
for suite in scripts/suites/*.sh; do
    [ -e "$suite" ] || continue
    echo "== $suite"
    start=$(date +%s)
    bash "$suite"
    echo "== $suite passed in $(( $(date +%s) - start )) s"
done
