"""Studies: a Table 5-1 cell reproduced (against the Rust CLI's own result and the
paper's published value), the paper's grid, column dicts."""

import numpy as np
import pytest

import roadwear
from conftest import read_csv

# Table 5-1, 80 km/h, 2 % crossfall, IRI 2 m/km: the paper's left–right difference, %.
PAPER_80_2_2 = 43.73
# crates/roadwear/tests/paper.rs: the mean over 10 seeds within 2.5 points for IRI ≤ 4.
BOUND_IRI_LE_4 = 2.5

CELL = {
    "speeds_kmh": [80],
    "crossfalls_pct": [2],
    "realizations": 10,
    "seed": 1,
    "roads": {"iri_m_per_km": [2]},
}


def test_table_5_1_cell_matches_the_paper_and_the_rust_library(cli, tmp_path):
    res = roadwear.sweep(CELL)
    runs, cells = res.runs, res.cells
    assert len(runs["lr_difference_pct"]) == 10 and list(runs["seed"]) == list(range(1, 11))
    mean = cells["lr_difference_pct_mean"][0]
    assert mean == pytest.approx(np.mean(runs["lr_difference_pct"]), rel=1e-12)
    assert abs(mean - PAPER_80_2_2) <= BOUND_IRI_LE_4, mean
    # The same study through the CLI (`roadwear sweep`): the same runs to 1e-12.
    study = tmp_path / "cell.toml"
    study.write_text(
        "speeds_kmh = [80]\ncrossfalls_pct = [2]\nrealizations = 10\nseed = 1\n"
        "[roads]\niri_m_per_km = [2]\n"
    )
    cli("sweep", study, "--out", tmp_path / "out")
    theirs = read_csv(tmp_path / "out" / "runs.csv")
    assert list(runs) == list(theirs)
    for k in ["p95_norm_left", "p95_norm_right", "lr_difference_pct", "dafc_left", "dlc_rear_right"]:
        np.testing.assert_allclose(runs[k], theirs[k], rtol=1e-12, atol=0, err_msg=k)
    theirs_cells = read_csv(tmp_path / "out" / "cells.csv")
    assert mean == pytest.approx(theirs_cells["lr_difference_pct_mean"][0], rel=1e-12)


def test_paper_grid_and_table_5_1():
    res = roadwear.paper(realizations=1, seed=1)
    t = res.table5_1
    assert list(t) == ["speed_kmh", "crossfall_pct", "iri_m_per_km", "ours_pct", "paper_pct", "diff_pp"]
    assert len(t["ours_pct"]) == 270 and res.total_rows == 270
    i = np.flatnonzero((t["speed_kmh"] == 80) & (t["crossfall_pct"] == 2) & (t["iri_m_per_km"] == 2))
    assert len(i) == 1 and t["paper_pct"][i[0]] == PAPER_80_2_2
    # Realization 0 of the one-cell sweep is this cell (the same seed, the same road shape).
    one = roadwear.sweep({**CELL, "realizations": 1})
    assert t["ours_pct"][i[0]] == pytest.approx(one.runs["lr_difference_pct"][0], rel=1e-9)
    np.testing.assert_allclose(t["diff_pp"], t["ours_pct"] - t["paper_pct"], atol=1e-12)
    assert len(res.failures["reason"]) == 0


def test_study_columns_make_data_frames():
    res = roadwear.sweep(
        {"speeds_kmh": [60, 100], "crossfalls_pct": [0, 3], "vehicles": ["rigid-6x4"],
         "roads": {"iri_m_per_km": [1, 4]}, "road": {"length_m": 200}},
        vehicles=["paper-4x2", roadwear.Vehicle.preset("rigid-6x4")],
    )
    runs = res.runs
    assert runs["vehicle"][:1] == ["paper-4x2"] and len(runs["vehicle"]) == 16
    assert runs["speed_kmh"].dtype == np.float64 and runs["seed"].dtype == np.int64
    assert runs["nonlinear_run"].dtype == np.bool_
    # The 4x2 has no drive2 axle: its cells are NaN, as the CSV's are empty.
    assert np.isnan(runs["dlc_drive2_left"][0]) and not np.isnan(runs["dlc_drive2_left"][-1])
    n = {len(c) for c in runs.values()}
    assert n == {16}
    pd = pytest.importorskip("pandas")
    assert pd.DataFrame(runs).shape == (16, len(runs))
    assert pd.DataFrame(res.cells).shape[0] == 16
    pl = pytest.importorskip("polars")
    assert pl.DataFrame(runs).shape == (16, len(runs))


def test_sweep_over_given_roads():
    road = roadwear.Road.generate(iri_m_per_km=3, seed=9)
    res = roadwear.sweep({"speeds_kmh": [80], "crossfalls_pct": [3], "roads": {"iri_m_per_km": [1]}},
                         roads={"measured": road})
    direct = roadwear.evaluate("paper-4x2", road, crossfall_pct=3)
    assert res.runs["road"] == ["measured"]
    for k in ["p95_norm_left", "lr_difference_pct", "dafc_right"]:
        assert res.runs[k][0] == pytest.approx(direct.criteria[k], rel=1e-9), k
