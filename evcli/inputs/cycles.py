"""Drive cycles: the bundled standard cycles, the user's CSV traces, and the time grid both
engines run on.

A cycle CSV has a header row and one row per sample: ``time_s`` (strictly increasing, from any
start), exactly one speed column of ``speed_kmh``, ``speed_mps`` or ``speed_mph`` (>= 0), and
optionally ``grade_pct`` (rise over run in percent, positive uphill). A header may also spell
the unit out (``time (s)``, ``speed [km/h]``, ``Speed (mph)``, ``grade [%]``). Lines starting
with ``#`` are comments; a byte-order mark and CRLF line ends are fine.
"""

from __future__ import annotations

import difflib
import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evcli import units
from evcli.errors import CycleError
from evcli.inputs.resources import bundled_dir, csv_number, csv_rows, read_text

SPEED_COLUMNS = {"speed_kmh": units.kmh_to_mps, "speed_mps": lambda v: v, "speed_mph": units.mph_to_mps}
KNOWN_COLUMNS = ["time_s", *SPEED_COLUMNS, "grade_pct"]
ALIASES = {"wltp": "wltc_class3b", "wltc": "wltc_class3b"}
MAX_ABS_GRADE_PCT = 100.0  # 45 degrees: anything steeper is not a road
MAX_SPEED_KMH = 500.0  # no road vehicle is faster: a larger value is a unit mix-up or a logging fault
MAX_SPEED = {
    "speed_kmh": MAX_SPEED_KMH,
    "speed_mps": MAX_SPEED_KMH / units.KMH_PER_MPS,
    "speed_mph": units.kmh_to_mps(MAX_SPEED_KMH) * units.MPH_PER_MPS,
}
GAP_NOTE_S = 10.0  # a step longer than this is called a gap in the notes


@dataclass(frozen=True)
class DriveCycle:
    """A speed (and grade) schedule against time  [s, m/s, -]."""

    name: str
    time_s: np.ndarray
    speed_mps: np.ndarray
    grade_frac: np.ndarray
    notes: tuple[str, ...] = ()  # what the loader repaired or resampled, to be shown to the user

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_m(self) -> float:
        """Trapezoidal distance of the schedule  [m]."""
        return float(np.trapezoid(self.speed_mps, self.time_s))

    @property
    def has_grade(self) -> bool:
        return bool(np.any(self.grade_frac != 0.0))

    def content_hash(self) -> str:
        """SHA-256 of the schedule's numbers (time, speed, grade), independent of file layout."""
        digest = hashlib.sha256()
        for array in (self.time_s, self.speed_mps, self.grade_frac):
            digest.update(np.ascontiguousarray(array, dtype="<f8").tobytes())
        return digest.hexdigest()

    def uniform_step_s(self) -> float | None:
        """The sample step if the samples are evenly spaced (within 1 microsecond), else None  [s]."""
        steps = np.diff(self.time_s)
        if steps.size and float(steps.max() - steps.min()) <= 1e-6:
            return float(steps.mean())
        return None

    def on_grid(self, time_step_s: float) -> CycleGrid:
        """The schedule resampled (linear interpolation) on a uniform grid of about ``time_step_s``.

        The step is shortened so that a whole number of steps spans the cycle exactly.
        """
        duration_s = self.duration_s
        wanted = duration_s / time_step_s
        if not wanted <= MAX_GRID_STEPS:  # also catches an overflow to inf
            raise CycleError(
                f"{self.name}: {duration_s:g} s at {time_step_s:g} s a step is {wanted:.3g} steps; evsim runs at most "
                f"{MAX_GRID_STEPS:,} a cycle (raise simulation.time_step_s or shorten the cycle)"
            )
        steps = max(int(np.ceil(wanted - 1e-9)), 1)
        dt_s = duration_s / steps if duration_s > 0 else time_step_s
        time_s = self.time_s[0] + dt_s * np.arange(steps + 1)
        speed_mps = np.interp(time_s, self.time_s, self.speed_mps)
        grade_frac = np.interp(time_s, self.time_s, self.grade_frac)
        return CycleGrid(self, time_s, dt_s, speed_mps, grade_frac)


@dataclass(frozen=True)
class CycleGrid:
    """A cycle on the engines' uniform time grid: row 0 is the start, row k ends step k."""

    cycle: DriveCycle
    time_s: np.ndarray
    time_step_s: float
    speed_mps: np.ndarray
    grade_frac: np.ndarray

    @property
    def steps(self) -> int:
        return int(self.time_s.shape[0] - 1)

    @property
    def distance_m(self) -> np.ndarray:
        """Distance along the schedule at each grid time (trapezoidal)  [m]."""
        step_m = 0.5 * (self.speed_mps[1:] + self.speed_mps[:-1]) * self.time_step_s
        return np.concatenate(([0.0], np.cumsum(step_m)))


def joined(cycles: list[DriveCycle], name: str) -> DriveCycle:
    """``cycles`` driven one after another as one cycle: each starts where the one before ended
    (its first sample, at the join, gives way to the last sample of the one before)."""
    time_parts, speed_parts, grade_parts = [cycles[0].time_s], [cycles[0].speed_mps], [cycles[0].grade_frac]
    end_s = cycles[0].time_s[-1]
    for cycle in cycles[1:]:
        time_parts.append(cycle.time_s[1:] - cycle.time_s[0] + end_s)
        speed_parts.append(cycle.speed_mps[1:])
        grade_parts.append(cycle.grade_frac[1:])
        end_s = time_parts[-1][-1]
    return DriveCycle(name, np.concatenate(time_parts), np.concatenate(speed_parts), np.concatenate(grade_parts))


def bundled_cycle_names() -> list[str]:
    """Names of the bundled cycles (file stems), sorted."""
    return sorted(p.stem for p in bundled_dir("cycles").glob("*.csv"))


def resolve_cycle(name_or_path: str) -> DriveCycle:
    """A bundled cycle by name (or alias), or a user's CSV by path."""
    key = name_or_path.strip().lower()
    key = ALIASES.get(key, key)
    names = bundled_cycle_names()
    if key in names:
        return load_cycle_csv(bundled_dir("cycles") / f"{key}.csv", name=key)
    path = Path(name_or_path)
    if path.suffix.lower() == ".csv" or path.exists() or "/" in name_or_path:
        return load_cycle_csv(path)
    close = difflib.get_close_matches(key, names + list(ALIASES), n=1, cutoff=0.5)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    raise CycleError(f"unknown cycle '{name_or_path}'{hint} (bundled: {', '.join(names)}; or give a CSV path)")


MAX_GRID_STEPS = 20_000_000  # 23 days at 0.1 s: a limit on the work (and memory) one run may ask for
MAX_CYCLE_BYTES = 256_000_000  # a day of 10 Hz logging is ~14 MB; more is not a drive cycle


def load_cycle_csv(path: Path | str, name: str | None = None) -> DriveCycle:
    """Read and validate a cycle CSV (format in the module docstring); errors name file and row.

    What is repaired is said in the cycle's ``notes``: identical duplicate rows are dropped, uneven
    steps and gaps are noted (the engines interpolate linearly onto their own grid).
    """
    path = Path(path)
    text = read_text(path, MAX_CYCLE_BYTES, "cycle CSV", CycleError, encoding="utf-8-sig")
    if "\x00" in text:
        raise CycleError(f"{path}: contains NUL bytes; expected a CSV text file")
    rows = csv_rows(path, text, CycleError)
    if not rows:
        raise CycleError(f"{path}: empty file; expected a header with time_s and a speed column")
    header_line, header = rows[0]
    columns = [canonical_column(path, header_line, cell) for cell in header]
    _check_header(path, header_line, columns)
    speed_column = next(c for c in columns if c in SPEED_COLUMNS)
    body = rows[1:]
    if not body:
        raise CycleError(f"{path}: no data rows after the header")
    if len(body) < 2:
        raise CycleError(f"{path}: only one data row; a cycle needs at least two samples")
    data = {c: np.empty(len(body)) for c in ("time_s", speed_column, "grade_pct") if c in columns}
    index = {c: columns.index(c) for c in data}
    for i, (line, row) in enumerate(body):
        if len(row) != len(columns):
            raise CycleError(f"{path}: row {line}: expected {len(columns)} values, got {len(row)}")
        for column, j in index.items():
            data[column][i] = csv_number(path, line, column, row[j], CycleError)
    lines = np.array([line for line, _ in body])
    time_s = data["time_s"]
    speed_raw = data[speed_column]
    grade_pct = data.get("grade_pct", np.zeros_like(time_s))
    notes: list[str] = []
    time_s, speed_raw, grade_pct, lines = _drop_duplicates(path, time_s, speed_raw, grade_pct, lines, notes)
    if len(time_s) < 2:
        raise CycleError(f"{path}: one distinct sample after dropping duplicates; a cycle needs at least two")
    steps = np.diff(time_s)
    if np.any(steps <= 0):
        bad = int(np.argmax(steps <= 0)) + 1
        raise CycleError(
            f"{path}: row {lines[bad]}: time_s must increase (got {time_s[bad]:g} after {time_s[bad - 1]:g})"
        )
    _check_range(path, lines, speed_raw, speed_column, 0.0, MAX_SPEED[speed_column])
    _check_range(path, lines, grade_pct, "grade_pct", -MAX_ABS_GRADE_PCT, MAX_ABS_GRADE_PCT)
    if steps.max() - steps.min() > 1e-6:
        notes.append(
            f"{path}: uneven time steps ({steps.min():g} to {steps.max():g} s): resampled by linear interpolation"
        )
        gap = int(np.argmax(steps))
        if steps[gap] > GAP_NOTE_S:
            notes.append(
                f"{path}: a gap of {steps[gap]:g} s after t = {time_s[gap]:g} s (row {lines[gap]}): "
                "speed interpolated linearly across it"
            )
    speed_mps = np.asarray(SPEED_COLUMNS[speed_column](speed_raw), dtype=float)
    return DriveCycle(name or path.stem, time_s, speed_mps, units.pct_to_frac(grade_pct), tuple(notes))


_UNIT_HEADER = re.compile(r"^\s*(time|speed|grade)\s*[\[(]\s*([^\])]+?)\s*[\])]\s*$", re.IGNORECASE)
_UNIT_NAMES = {
    "time": {"s": "time_s", "sec": "time_s", "secs": "time_s", "seconds": "time_s"},
    "speed": {
        "km/h": "speed_kmh",
        "kmh": "speed_kmh",
        "kph": "speed_kmh",
        "m/s": "speed_mps",
        "mps": "speed_mps",
        "mph": "speed_mph",
        "mi/h": "speed_mph",
    },
    "grade": {"%": "grade_pct", "pct": "grade_pct", "percent": "grade_pct"},
}


def canonical_column(path: Path, line: int, cell: str) -> str:
    """A header cell as a column name: ``speed_kmh`` as it is, or with its unit written out
    (``speed [km/h]``, ``Speed (mph)``, ``time (s)``, ``grade [%]``)."""
    name = cell.strip()
    if name in KNOWN_COLUMNS:
        return name
    match = _UNIT_HEADER.match(name)
    if match:
        quantity, unit = match.group(1).lower(), match.group(2).strip().lower().replace(" ", "")
        canonical = _UNIT_NAMES[quantity].get(unit)
        if canonical is None:
            known = ", ".join(_UNIT_NAMES[quantity])
            raise CycleError(f"{path}: row {line}: column '{name}': unknown unit for {quantity} (known: {known})")
        return canonical
    return name


def _drop_duplicates(path, time_s, speed, grade, lines, notes) -> tuple:
    """Rows repeating the previous time: dropped if identical, an error if they disagree."""
    repeat = np.flatnonzero(np.diff(time_s) == 0) + 1
    if repeat.size == 0:
        return time_s, speed, grade, lines
    for i in repeat:
        if speed[i] != speed[i - 1] or grade[i] != grade[i - 1]:
            raise CycleError(
                f"{path}: row {lines[i]}: time_s {time_s[i]:g} repeats row {lines[i - 1]} with a different value"
            )
    notes.append(f"{path}: {repeat.size} duplicate row(s) dropped (the first is row {lines[repeat[0]]})")
    keep = np.ones(len(time_s), dtype=bool)
    keep[repeat] = False
    return time_s[keep], speed[keep], grade[keep], lines[keep]


def _check_range(path: Path, lines, values, column: str, low: float, high: float) -> None:
    bad = np.flatnonzero((values < low) | (values > high))
    if bad.size:
        i = int(bad[0])
        what = ">= 0" if low == 0 and values[i] < 0 else f"within [{low:g}, {high:g}]"
        raise CycleError(f"{path}: row {lines[i]}: {column} must be {what} (got {values[i]:g})")


def _check_header(path: Path, line: int, columns: list[str]) -> None:
    for column in columns:
        if column not in KNOWN_COLUMNS:
            close = difflib.get_close_matches(column, KNOWN_COLUMNS, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise CycleError(
                f"{path}: row {line}: unknown column '{column}'{hint} (expected time_s, one of "
                f"{', '.join(SPEED_COLUMNS)}, optional grade_pct)"
            )
    if "time_s" not in columns:
        raise CycleError(f"{path}: row {line}: missing column 'time_s' (header is {','.join(columns)})")
    speeds = [c for c in columns if c in SPEED_COLUMNS]
    if len(speeds) != 1:
        found = ", ".join(speeds) if speeds else "none"
        raise CycleError(
            f"{path}: row {line}: expected exactly one speed column of {', '.join(SPEED_COLUMNS)} (found {found})"
        )
    duplicates = {c for c in columns if columns.count(c) > 1}
    if duplicates:
        raise CycleError(f"{path}: row {line}: duplicate column '{sorted(duplicates)[0]}'")
