"""roadwear: dynamic road wear of heavy vehicles on dual-track roads with crossfall.

A thin front end over the Rust library (MODEL.md): roads, vehicles, one run
(`evaluate`) and studies (`sweep`, `paper`). Arrays are NumPy float64; tables are
column dicts (`{name: column}`) that `pandas.DataFrame(d)` and `polars.DataFrame(d)`
take directly. Every input the library refuses raises `RoadwearError`, a
`ValueError` whose message names the field. Runs release the GIL.

Units are in the names: `_m`, `_kmh`, `_pct`, `_n` (newtons), `_m_per_km`.
Networks (`roadwear network`) are not bound yet.
"""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
# A column dict: float64/int64/bool arrays, or lists (text; whole numbers with None).
Columns = Dict[str, Union[npt.NDArray[Any], List[Any]]]
StrPath = Union[str, "PathLike[str]"]

class RoadwearError(ValueError):
    """Input the library refused, or a run it could not carry out; the message names the field."""

class Road:
    """A uniformly sampled road profile with one or two tracks (left, right), metres."""

    def __init__(
        self,
        elevations_m: npt.ArrayLike,
        dx_m: float,
        start_m: float = 0.0,
        section_m: Optional[Tuple[float, float]] = None,
    ) -> None:
        """From elevations of shape (n, 2) (left, right) or (n,) (one track), m,
        sampled every `dx_m` from `start_m`; `section_m` records an evaluated section.
        The data are copied once into the road."""
    @staticmethod
    def generate(
        iri_m_per_km: Optional[float] = None,
        *,
        iso_class: Optional[str] = None,
        gd0_m3: Optional[float] = None,
        seed: int = 1,
        length_m: float = 1000.0,
        lead_in_m: float = 100.0,
        tail_m: float = 10.0,
        dx_m: float = 0.05,
        waviness: float = 2.0,
        track_width_m: float = 2.0,
        coherence: str = "isotropic",
    ) -> "Road":
        """An ISO 8608 dual-track road (MODEL.md 2) scaled to exactly one of
        `iri_m_per_km` (the left track's IRI over the section), `iso_class` ("A"–"H")
        or `gd0_m3`; section `[lead_in_m, lead_in_m + length_m]`, then `tail_m` of road
        (make it at least the vehicle's `length_m` + 1 for long vehicles).
        `coherence`: "isotropic", "independent" or "identical". Same seed, same road
        on every machine."""
    @staticmethod
    def read(
        path: StrPath,
        *,
        left_channel: Union[str, int, None] = None,
        right_channel: Union[str, int, None] = None,
    ) -> "Road":
        """A profile file, CSV or ERD (by extension, else by content); channels by
        name or 1-based number, as `roadwear simulate --left-channel`."""
    @property
    def left_m(self) -> FloatArray:
        """Left track elevations, m: a read-only view of the road (no copy)."""
    @property
    def right_m(self) -> FloatArray:
        """Right track elevations, m (the left one for a one-track road); read-only, no copy."""
    @property
    def distance_m(self) -> FloatArray:
        """Distance of each sample, m (a new array)."""
    @property
    def dx_m(self) -> float: ...
    @property
    def start_m(self) -> float: ...
    @property
    def end_m(self) -> float: ...
    @property
    def section_m(self) -> Optional[Tuple[float, float]]:
        """The recorded or generated evaluated section, m, or None."""
    @property
    def track_names(self) -> List[str]: ...
    @property
    def title(self) -> str: ...
    @property
    def notes(self) -> List[str]:
        """What the file reader noted (channels used)."""
    def iri_m_per_km(
        self, from_m: Optional[float] = None, to_m: Optional[float] = None
    ) -> Tuple[float, float]:
        """IRI (ASTM E1926) of the left and right tracks over [from_m, to_m]
        (default: the section, else the whole road), m/km."""
    def __len__(self) -> int: ...

class Vehicle:
    """A checked vehicle of any layout (MODEL.md 6)."""

    def __init__(self, spec: StrPath = "paper-4x2") -> None:
        """A preset name or a vehicle file path (a path that exists wins), as `--vehicle`."""
    @staticmethod
    def preset(name: str) -> "Vehicle":
        """A preset: "paper-4x2", "rigid-6x4", "tractor-semitrailer-3s3", "b-double"."""
    @staticmethod
    def presets() -> List[str]: ...
    @staticmethod
    def read(path: StrPath) -> "Vehicle":
        """A vehicle file (TOML, the units form or the paper's flat form)."""
    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> "Vehicle":
        """The vehicle file's keys as a dict: flat form `{"m_s": 15000, ...}` (keys not
        given stay at Table 3-1) or units form `{"units": [{...}], "couplings": [...]}`.
        Checked by the file reader; an error names the key."""
    @property
    def label(self) -> str:
        """The name results use: preset name, path as given, or the dict's `name`."""
    @property
    def name(self) -> str: ...
    @property
    def axle_names(self) -> List[str]: ...
    @property
    def wheel_names(self) -> List[str]:
        """`<axle>_left`, `<axle>_right`, … (a dual pair is one wheel)."""
    @property
    def length_m(self) -> float:
        """First to last axle, m."""
    def show(self, crossfall_pct: float = 0.0) -> Dict[str, Any]:
        """At rest (`roadwear vehicle show --json`'s summary): name, crossfall_pct,
        units, total_mass_kg, axles (static_left_n, static_right_n, …), groups, modes
        (frequency_hz, damping_ratio, energy_share), coords."""

class RunResult:
    """One run (`roadwear simulate`'s forces.csv and summary.json). The dicts are
    built on first access and kept (`r.forces is r.forces`); the force arrays and
    the aggregate series cost nothing until `forces` is read."""

    forces: Columns
    """`distance_m`, `<wheel>_n` per wheel (N), `aggregate_left_n<p>`,
    `aggregate_right_n<p>` (N^p): float64 arrays, one value per station."""
    criteria: Dict[str, float]
    """MODEL.md 4: power, static_aggregate_zero_crossfall(_right), static_aggregate_left/right,
    p95_left/right, p95_norm_left/right, lr_difference_pct, dafc_left/right,
    dlc_<wheel>, mean_force_<wheel>_n, static_lef_left/right, liftoff_fraction."""
    static_loads_n: Dict[str, float]
    static_loads_zero_crossfall_n: Dict[str, float]
    load_equivalency: Dict[str, Dict[str, float]]
    iri_m_per_km: Tuple[Optional[float], Optional[float]]
    section_m: Tuple[float, float]
    start_m: float
    lead_in_m: float
    wheel_names: List[str]
    liftoff_stations: int
    liftoff_steps: int
    warnings: List[str]
    warning_kinds: List[str]

def evaluate(
    vehicle: Union[Vehicle, StrPath],
    road: Road,
    *,
    speed_kmh: float = 80.0,
    crossfall_pct: float = 0.0,
    power: float = 4.0,
    lead_in_m: Optional[float] = None,
    length_m: Optional[float] = None,
    section_m: Optional[Tuple[float, float]] = None,
) -> RunResult:
    """Drive `vehicle` over `road` at `speed_kmh` on `crossfall_pct` (positive: the
    road falls to the left) with force exponent `power`. Stations as `roadwear
    simulate` picks them: the road's section (generated roads have one) unless
    `lead_in_m`/`length_m`/`section_m` is given; `section_m` starts the run
    `lead_in_m` (default 100 m) before it; else from the start + `lead_in_m`
    (default 100 m) for `length_m` (default: to the end)."""

class StudyResult:
    """A study's tables as column dicts, with the CLI's columns."""

    runs: Columns
    """One row per run and exponent (runs.csv)."""
    cells: Columns
    """One row per cell over the realizations (cells.csv): `<measure>_{mean,std,ci95_lo,ci95_hi,p2_5,p97_5}`."""
    failures: Columns
    """Failed runs with the library's reason (failures.csv)."""
    table5_1: Optional[Columns]
    """`paper` only: speed_kmh, crossfall_pct, iri_m_per_km, ours_pct, paper_pct, diff_pp (+ spread columns)."""
    total_rows: int

def sweep(
    study: Union[StrPath, Mapping[str, Any]],
    *,
    vehicles: Optional[Sequence[Union[Vehicle, StrPath]]] = None,
    roads: Optional[Mapping[str, Road]] = None,
    threads: Optional[int] = None,
) -> StudyResult:
    """A full-factorial study (`roadwear sweep`): a study file or a dict with its
    keys (relative paths from the working directory). `vehicles` and `roads`
    ({label: Road}) replace the study's when given. `threads`: worker threads
    (default one per core). Results do not depend on the thread count."""

def paper(
    *,
    realizations: int = 1,
    seed: int = 1,
    vehicle: Union[Vehicle, StrPath, None] = None,
    threads: Optional[int] = None,
) -> StudyResult:
    """The paper's study (`roadwear paper`): Table 3-1 truck (or `vehicle`),
    IRI 0.5–10 × crossfall 0–5 % × 40–120 km/h, n = 4, seeds seed, seed+1, …"""

class NetworkResult:
    """A network's results as column dicts, with the CLI's columns."""

    segments: Columns
    """Per section, vehicle and segment (segments.csv): section_id, direction, lane, vehicle, speed_kmh, then the segment columns."""
    fleet: Columns
    """Per section and segment (fleet.csv): the fleet's dynamic ESALs per day per wheel path and their ratio."""
    sections: List[Dict[str, Any]]
    """Per section in file order: {"id", "status": "done" or "failed", "error": None or the reason}."""

def network(path: StrPath, *, threads: Optional[int] = None) -> NetworkResult:
    """A network file (`roadwear network`): its sections (profiles, geometry, chainage
    offsets) under its fleet, sections in parallel and held whole; a section that
    fails is reported in `sections` and skipped. Results do not depend on `threads`."""

