"""roadwear.network: the example network's sections under its fleet, against the CLI."""

import os
import pathlib

import numpy as np
import pytest

import roadwear

EXAMPLE = pathlib.Path(__file__).resolve().parents[3] / "examples" / "network" / "network.toml"


def test_the_fleet_adds_up_and_threads_do_not_matter():
    a = roadwear.network(EXAMPLE, threads=1)
    b = roadwear.network(EXAMPLE, threads=2)
    assert [s["status"] for s in a.sections] == ["done", "done", "done"]
    for col, values in a.segments.items():
        other = b.segments[col]
        if isinstance(values, np.ndarray):
            assert np.array_equal(values, other, equal_nan=True), col
        else:
            assert values == other, col
    # fleet ESALs per day = sum over the fleet of trucks per day x ESALs per pass.
    trucks = {"rigid-6x4": 400.0, "tractor-semitrailer-3s3": 900.0, "b-double": 250.0}
    seg = a.segments
    for i, (sid, frm) in enumerate(zip(a.fleet["section_id"], a.fleet["from_m"])):
        for side in ("left", "right"):
            want = sum(
                trucks[v] * e
                for v, s, f, e in zip(seg["vehicle"], seg["section_id"], seg["from_m"], seg[f"esal_{side}"])
                if s == sid and f == frm
            )
            assert a.fleet[f"esal_per_day_{side}"][i] == pytest.approx(want, rel=1e-12)


def test_a_broken_section_is_reported_and_skipped(tmp_path):
    text = EXAMPLE.read_text().replace('profile = "b2-east.csv"', 'profile = "missing.csv"')
    net = tmp_path / "network.toml"
    net.write_text(text.replace('"a1-', f'"{EXAMPLE.parent}/a1-').replace('"b2-', f'"{EXAMPLE.parent}/b2-'))
    r = roadwear.network(net)
    status = [s["status"] for s in r.sections]
    assert status == ["done", "done", "failed"]
    assert "missing.csv" in r.sections[2]["error"]
    assert set(r.fleet["section_id"]) == {"A1-N-1", "A1-S-1"}


def test_segments_are_the_cli_s(cli, tmp_path):
    from conftest import read_csv

    out = tmp_path / "out"
    cli("network", EXAMPLE, "--out", out)
    want = read_csv(out / "segments.csv")
    got = roadwear.network(EXAMPLE).segments
    for col in ("p95_norm_left", "p95_norm_right", "esal_left", "dafc_right", "crossfall_pct_mean"):
        assert np.array_equal(got[col], want[col]), col


def test_a_bad_network_file_raises_value_error_naming_the_key(tmp_path):
    net = tmp_path / "network.toml"
    net.write_text('[[sections]]\nid = "a"\nprofile = "a.csv"\ncrossfall_pct = 2\n[[fleet]]\nvehicle = "rigid-6x4"\ntrucks_per_day = 1\nspeed_kmh = 900\n')
    with pytest.raises(ValueError, match="fleet\\[0\\].speed_kmh"):
        roadwear.network(net)
