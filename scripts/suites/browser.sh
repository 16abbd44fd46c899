#!/usr/bin/env bash
# The study reports in a real browser: installs Debian's chromium if
# /usr/bin/chromium is missing (as root), runs `roadwear paper`, a small
# `roadwear sweep` and examples/network with --report, opens each report.html in
# headless Chromium (scripts/suites/browser_check.py, Python's standard library
# only) and checks the DOM (every table and figure present and non-empty, the
# figures laid out), that there is no console error and no request out of the
# file; keeps a screenshot in target/test-artifacts/report.png (and the sweep's
# and the network's beside it). Stops the browsers it starts and removes its
# temporary files.
#
# The binary is the debug one `cargo test --workspace` has just built (a release
# build takes minutes on a small machine; ROADWEAR_PROFILE=release for that one).
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
target="${CARGO_TARGET_DIR:-$root/target}"
profile="${ROADWEAR_PROFILE:-debug}"
chromium="${CHROMIUM:-/usr/bin/chromium}"
artifacts="$root/target/test-artifacts"

if [ ! -x "$chromium" ]; then
    if [ "$(id -u)" != 0 ]; then
        echo "browser suite: $chromium is missing; install Debian's chromium (apt-get install chromium) as root" >&2
        exit 1
    fi
    echo "-- apt-get install chromium"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq chromium >/dev/null
fi

echo "-- build roadwear ($profile)"
if [ "$profile" = release ]; then
    cargo build -q --locked --release -p roadwear-cli
else
    cargo build -q --locked -p roadwear-cli
fi
bin="$target/$profile/roadwear"

work=$(mktemp -d /tmp/roadwear-browser.XXXXXX)
trap 'rm -rf "$work"' EXIT
mkdir -p "$artifacts"
check=(python3 "$root/scripts/suites/browser_check.py" --chromium "$chromium")

echo "-- roadwear paper --report"
"$bin" paper --report --out "$work/paper" >/dev/null
"${check[@]}" --screenshot "$artifacts/report.png" "$work/paper/report.html" \
    table-table5-1-grid=30 table-table5-1-diff=30 table-table5-1-bands=3 \
    table-table5-1=270 table-section5=4 figure-5-1 figure-4-4

echo "-- roadwear sweep --report"
cat >"$work/study.toml" <<'EOF'
speeds_kmh = [60, 80]
crossfalls_pct = [0, 2, 4]
realizations = 2
[roads]
iri_m_per_km = [1, 3]
classes = ["C"]
[road]
length_m = 300
lead_in_m = 100
EOF
"$bin" sweep "$work/study.toml" --report --out "$work/sweep" >/dev/null 2>&1
"${check[@]}" --screenshot "$artifacts/report-sweep.png" "$work/sweep/report.html" \
    table-cells=18 table-road-iri=3 figure-sweep

echo "-- roadwear network --report"
"$bin" network examples/network/network.toml --report --out "$work/network" 2>/dev/null
"${check[@]}" --screenshot "$artifacts/report-network.png" "$work/network/report.html" \
    table-fleet=3 table-sections=3 table-section-p95=9 table-fleet-esal \
    figure-map-A1-N-1 figure-map-A1-S-1 figure-map-B2-E-1
