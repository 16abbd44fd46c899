"""Bad input raises ValueError (roadwear.RoadwearError) with the library's
message, which names the field."""

import numpy as np
import pytest

import roadwear


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda: roadwear.Vehicle.from_dict({"m_s": -5}), "`m_s`"),
        (lambda: roadwear.Vehicle.from_dict({"units": [{"mass_kg": 1}]}), "`units[0]."),
        (lambda: roadwear.Vehicle.preset("nope"), "`preset`"),
        (lambda: roadwear.Road.generate(iri_m_per_km=2, dx_m=-1), "`dx_m`"),
        (lambda: roadwear.Road.generate(iri_m_per_km=2, coherence="partial"), "`coherence`"),
        (lambda: roadwear.Road(np.zeros((10, 3)), 0.05), "`elevations_m`"),
        (lambda: roadwear.Road(np.zeros((10, 2)), 0.0), "`dx_m`"),
        (lambda: roadwear.evaluate("paper-4x2", roadwear.Road.generate(iri_m_per_km=2), speed_kmh=-3), "`speed_kmh`"),
        (lambda: roadwear.evaluate("paper-4x2", roadwear.Road.generate(iri_m_per_km=2), lead_in_m=1), "`lead_in_m`"),
        (lambda: roadwear.sweep({"speeds_kmh": [80], "crossfalls_pct": [0], "roads": {"iri_m_per_km": [-1]}}),
         "`roads.iri_m_per_km`"),
        (lambda: roadwear.sweep({"speedz_kmh": [80]}), "`speedz_kmh`"),
        (lambda: roadwear.paper(realizations=0), "`realizations`"),
    ],
)
def test_bad_input_raises_value_error_naming_the_field(call, field):
    with pytest.raises(ValueError, match=None) as e:
        call()
    assert isinstance(e.value, roadwear.RoadwearError)
    assert field in str(e.value), str(e.value)


def test_bad_vehicle_file_names_file_line_and_key(tmp_path):
    p = tmp_path / "truck.toml"
    p.write_text("m_s = 15000\nk_f = -3\n")
    with pytest.raises(ValueError) as e:
        roadwear.Vehicle.read(p)
    assert str(e.value).startswith(f"{p}:2: field `k_f`"), str(e.value)


def test_missing_and_bad_profile_files(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        roadwear.Road.read(tmp_path / "none.csv")
    p = tmp_path / "road.csv"
    p.write_text("distance_m,elevation_m\n0,1\n0.05,NaN\n")
    with pytest.raises(ValueError) as e:
        roadwear.Road.read(p)
    assert str(e.value) == f"{p}:3: field `elevation_m`: found `NaN`, expected a finite number"


def test_vehicle_from_dict_keeps_the_rest_at_table_3_1():
    v = roadwear.Vehicle.from_dict({"name": "heavier", "m_s": 16000})
    assert v.label == "heavier"
    base = roadwear.Vehicle.from_dict({"m_s": 15000}).show()
    s = v.show()
    # Only the sprung mass changed: 1000 kg more, 9810 N more on the axles.
    assert s["total_mass_kg"] == pytest.approx(base["total_mass_kg"] + 1000.0, abs=1e-9)
    total = lambda x: sum(a["static_n"] for a in x["axles"])
    assert total(s) == pytest.approx(total(base) + 1000.0 * 9.81, rel=1e-12)
