"""Python overhead of `roadwear.evaluate` against the Rust call (BENCHMARKS.md).

Times `roadwear.evaluate` on the inputs of `examples/evaluate_timing.rs` and runs
that example for the Rust median; prints both medians and their ratio. Alternates
the two in ROUNDS rounds so a machine that slows down hurts both alike.

    python crates/roadwear-py/benches/python_overhead.py [ROUNDS]
"""

import os
import statistics
import subprocess
import sys
import time

import roadwear

ROUNDS = int(sys.argv[1]) if len(sys.argv) > 1 else 5
REPEATS = 100
HERE = os.path.dirname(os.path.abspath(__file__))
MANIFEST = os.path.join(HERE, "..", "Cargo.toml")

road = roadwear.Road.generate(iri_m_per_km=2.0, seed=1)
vehicle = roadwear.Vehicle.preset("paper-4x2")


def python_median():
    times = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        roadwear.evaluate(vehicle, road, speed_kmh=80, crossfall_pct=2)
        times.append(time.perf_counter() - t)
    return statistics.median(times), min(times)


def rust_median():
    cmd = ["cargo", "run", "-q", "--release", "--example", "evaluate_timing",
           "--manifest-path", MANIFEST, "--", str(REPEATS)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.split()
    return float(out[0]), float(out[1])


rust_median()  # build it first
ratios, best = [], []
for i in range(ROUNDS):
    (py, py_min), (rs, rs_min) = python_median(), rust_median()
    ratios.append(py / rs)
    best.append(py_min / rs_min)
    print(f"round {i}: median python {py * 1e3:.3f} ms, rust {rs * 1e3:.3f} ms, ratio {py / rs:.4f}; "
          f"min {py_min * 1e3:.3f} / {rs_min * 1e3:.3f} ms, ratio {py_min / rs_min:.4f}")
print(f"median over rounds of the ratio python/rust: medians {statistics.median(ratios):.4f}, "
      f"minima {statistics.median(best):.4f}")
