"""Shared fixtures: the `roadwear` CLI binary built from the workspace (for the
tests that compare with its output files)."""

import os
import shutil
import subprocess

import pytest


@pytest.fixture(scope="session")
def cli():
    """Run the `roadwear` binary named by $ROADWEAR_BIN (scripts/suites/python.sh sets it)."""
    exe = os.environ.get("ROADWEAR_BIN") or shutil.which("roadwear")
    if not exe or not os.path.exists(exe):
        pytest.skip("no roadwear CLI binary: set ROADWEAR_BIN (scripts/suites/python.sh does)")

    def run(*args):
        subprocess.run([exe, *map(str, args)], check=True, capture_output=True)

    return run


def read_csv(path):
    """A roadwear CSV (after its `#` lines) as {column: float64 array}."""
    import numpy as np

    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    header = lines[0].strip().split(",")
    rows = [line.rstrip("\n").split(",") for line in lines[1:]]
    out = {}
    for j, name in enumerate(header):
        col = [r[j] for r in rows]
        try:
            out[name] = np.array([float(x) if x else np.nan for x in col])
        except ValueError:
            out[name] = col
    return out
