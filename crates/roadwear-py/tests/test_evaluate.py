"""`roadwear.evaluate`: forces against the static loads of MODEL.md 3.5 and
against `roadwear simulate`'s forces.csv; arrays and column dicts; the GIL."""

import threading
import time

import numpy as np
import pytest

import roadwear
from conftest import read_csv


def test_flat_road_gives_the_static_wheel_loads():
    # MODEL.md 3.5: 30 615.6 N per front tyre, 39 064.8 N per rear tyre at 0 % crossfall;
    # on a flat road the truck starts at rest in equilibrium and stays there.
    flat = roadwear.Road(np.zeros((22_201, 2)), 0.05)
    res = roadwear.evaluate(roadwear.Vehicle.preset("paper-4x2"), flat, crossfall_pct=0.0, length_m=1000)
    f = res.forces
    assert list(f) == [
        "distance_m",
        "front_left_n",
        "front_right_n",
        "rear_left_n",
        "rear_right_n",
        "aggregate_left_n4",
        "aggregate_right_n4",
    ]
    assert len(f["distance_m"]) == 20_001  # 1 km at 0.05 m after the 100 m lead-in
    assert f["distance_m"][0] == pytest.approx(100.0) and f["distance_m"][-1] == pytest.approx(1100.0)
    for wheel, load in [("front", 30_615.6), ("rear", 39_064.8)]:
        for side in ["left", "right"]:
            col = f[f"{wheel}_{side}_n"]
            assert col.dtype == np.float64
            assert np.all(np.abs(col - load) < 0.1), (wheel, side)
            assert np.ptp(col) < 1e-6
            assert res.static_loads_n[f"{wheel}_{side}"] == pytest.approx(load, abs=0.1)
    # The aggregate is the sum over the axles of P^4 (paper Eq. 2).
    agg = f["front_left_n"] ** 4 + f["rear_left_n"] ** 4
    np.testing.assert_allclose(f["aggregate_left_n4"], agg, rtol=1e-14)
    c = res.criteria
    assert c["p95_norm_left"] == pytest.approx(1.0, abs=1e-9)
    assert c["lr_difference_pct"] == pytest.approx(0.0, abs=1e-7)
    assert c["dafc_left"] == pytest.approx(1.0, abs=1e-9)


def test_forces_equal_the_cli_simulate_csv(cli, tmp_path):
    out = tmp_path / "run"
    cli("simulate", "--iri", 3, "--seed", 4, "--speed", 70, "--crossfall", 2.5,
        "--vehicle", "rigid-6x4", "--out", out)
    csv = read_csv(out / "forces.csv")
    v = roadwear.Vehicle.preset("rigid-6x4")
    road = roadwear.Road.generate(iri_m_per_km=3, seed=4, tail_m=max(10.0, v.length_m + 1.0))
    res = roadwear.evaluate(v, road, speed_kmh=70, crossfall_pct=2.5)
    assert list(res.forces) == list(csv)
    for name, col in res.forces.items():
        # The CSV prints the shortest round-trip form: the same numbers exactly.
        np.testing.assert_allclose(col, csv[name], rtol=1e-12, atol=0, err_msg=name)
    import json

    summary = json.loads((out / "summary.json").read_text())
    for k in ["p95_norm_left", "p95_norm_right", "lr_difference_pct", "dafc_left", "dafc_right"]:
        assert res.criteria[k] == pytest.approx(summary[k], rel=1e-12), k


def test_dicts_are_built_once_and_agree_with_the_criteria():
    # The dicts are built on first access (criteria first here, forces after) and
    # kept; the force columns are the series the criteria came from: p95 of the
    # aggregate (numpy's linear percentile), DAFC 1 + 1.65 sigma_A/m_A with m_A the
    # path's static aggregate (paper Eq. 3, MODEL.md 4), DLC std/mean (population std).
    res = roadwear.evaluate("paper-4x2", roadwear.Road.generate(iri_m_per_km=3, seed=2), crossfall_pct=2)
    c = res.criteria
    assert res.criteria is c and res.load_equivalency is res.load_equivalency
    assert repr(res).endswith("stations=20001)")
    f = res.forces
    assert res.forces is f and len(f["distance_m"]) == 20_001
    for side in ["left", "right"]:
        agg = f[f"aggregate_{side}_n4"]
        assert c[f"p95_{side}"] == pytest.approx(np.percentile(agg, 95), rel=1e-12)
        assert c[f"dafc_{side}"] == pytest.approx(1 + 1.65 * agg.std() / c[f"static_aggregate_{side}"], rel=1e-9)
    fl = f["front_left_n"]
    assert c["dlc_front_left"] == pytest.approx(fl.std() / fl.mean(), rel=1e-9)
    assert c["mean_force_front_left_n"] == pytest.approx(fl.mean(), rel=1e-12)


def test_road_arrays_are_read_only_views_and_round_trip():
    road = roadwear.Road.generate(iri_m_per_km=2, seed=3)
    left = road.left_m
    assert left.dtype == np.float64 and not left.flags.writeable
    assert not left.flags.owndata  # a view of the road's own samples
    with pytest.raises(ValueError):
        left[0] = 1.0
    assert len(road) == len(left) == 22_201 and road.section_m == (100.0, 1100.0)
    iri_left, _ = road.iri_m_per_km()
    assert iri_left == pytest.approx(2.0, rel=1e-9)  # scaled to the target over the section
    # The same samples as an (n, 2) array give the same road and the same run.
    again = roadwear.Road(np.column_stack([road.left_m, road.right_m]), road.dx_m,
                          section_m=road.section_m)
    np.testing.assert_array_equal(again.right_m, road.right_m)
    a = roadwear.evaluate("paper-4x2", road, crossfall_pct=3)
    b = roadwear.evaluate("paper-4x2", again, crossfall_pct=3)
    np.testing.assert_array_equal(a.forces["rear_left_n"], b.forces["rear_left_n"])


def test_column_dicts_make_data_frames():
    res = roadwear.evaluate("paper-4x2", roadwear.Road.generate(iri_m_per_km=2), crossfall_pct=2)
    n = len(res.forces["distance_m"])
    assert all(isinstance(c, np.ndarray) and c.shape == (n,) for c in res.forces.values())
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame(res.forces)
    assert df.shape == (n, 7) and df["front_left_n"].dtype == np.float64
    pl = pytest.importorskip("polars")
    assert pl.DataFrame(res.forces).shape == (n, 7)


def test_the_gil_is_released_during_a_run():
    # A 100 km road: one run takes long enough (≥ 0.1 s) that a held GIL would stall
    # the main thread for all of it; released, the main thread keeps running.
    road = roadwear.Road.generate(iri_m_per_km=2, length_m=100_000)
    t0 = time.perf_counter()
    roadwear.evaluate("paper-4x2", road)
    single = time.perf_counter() - t0
    done = threading.Event()

    def work():
        roadwear.evaluate("paper-4x2", road)
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    last = time.perf_counter()
    worst_gap = 0.0
    while not done.is_set():
        now = time.perf_counter()
        worst_gap = max(worst_gap, now - last)
        last = now
    worker.join()
    assert single > 0.05
    assert worst_gap < 0.5 * single, (worst_gap, single)
