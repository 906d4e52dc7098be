"""Logged drives of a real car as drive cycles with their measurements (``evsim cycles import``
of a vehicle log): the cycle evsim drives (time, speed, height along the road, the measured
auxiliary loads) and, beside it in the same CSV, the channels it is compared with (battery
terminal voltage and current, the terminal energy, SOC, ambient and battery temperature).

How a log is read (docs/measured-drives.md says why):

1. **Columns by name.** A header cell is a channel's name with its unit in brackets
   (``Battery Voltage [V]``, TU Munich's format: the brackets may be mismatched, ``[%)``, and the
   names carry stray spaces) or evsim's own column names (``battery_voltage_v``); a column a
   ``--time``/``--speed``/... option names is taken with the unit the option or its brackets
   give. Columns of no known channel are ignored and counted. Semicolons or commas; UTF-8 or
   Latin-1 (the degree sign of TU Munich's ``[°C]``); gzipped files as they are.
2. **Rows.** Rows at the ends without a time or a speed are trimmed; one inside is dropped; a row
   repeating the time before it is dropped; each is counted in a note. A cell that is not a number
   is refused, one line naming the row and the column. An optional channel empty in some rows is
   read linearly in time between the rows that have it; empty in more than half, it is left out.
3. **The current's sign.** evsim counts discharge positive. A log's convention is given
   (``--discharge-current positive|negative``) or decided from the drive: the median current
   while the car accelerates (above ``SIGN_ACCELERATION_MPS2`` at more than ``SIGN_SPEED_KMH``)
   is a discharge; a log with too few such samples is decided by its net energy (a drive
   discharges its battery). The header says which.
4. **The cycle** is made as the track import makes one (``tracks.track_to_cycle``: 1 s, heights
   along the distance, smoothed), with the auxiliary loads the log measured (heater, A/C: each
   left out by ``--leave-out``) as ``aux_power_w``, read at each second (the engines take a
   cycle's auxiliary load linear between its samples).
5. **The measurements on the cycle's seconds**: voltage, current, SOC and temperatures read at
   each second; the terminal energy as its running integral at the log's own rate (each sample's
   V I over the interval ending at it, as evsim's traces book a step), so that any stretch's
   energy is a difference of two rows, exact to the log.
"""

from __future__ import annotations

import csv
import gzip
import io
import re
import zlib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from evcli import units
from evcli.errors import CycleError
from evcli.inputs import tracks
from evcli.inputs.cycles import (
    COLUMN_RANGES,
    MAX_AUX_POWER_W,
    MEASURED_COLUMNS,
    DriveCycle,
    load_cycle_csv,
    parse_cycle_text,
)
from evcli.inputs.resources import read_input

MAX_LOG_BYTES = 512_000_000  # a day of 10 Hz logging of 50 channels is about 300 MB uncompressed
SIGN_ACCELERATION_MPS2 = 0.5  # clearly accelerating: the motor draws from the battery
SIGN_SPEED_KMH = 10.0  # above a creep, where the accelerations of a speed signal are real
SIGN_MIN_SAMPLES = 10  # fewer samples than this do not decide a sign
MOST_EMPTY_FRAC = 0.5  # an optional channel empty in more rows than this is left out
STANDSTILL_SAMPLES = 30  # at least this many samples at rest check an auxiliary channel against the battery
AUX_EXCESS_W = 200.0  # an auxiliary load reading more than the battery delivers at rest, by this much, is faulty

# channel -> (names it goes by in a header, lower case; units it may come in -> factor to SI)
CELSIUS = {"°c": 1.0, "c": 1.0, "degc": 1.0, "deg c": 1.0}
CHANNELS = {
    "time": (("time",), {"s": 1.0, "ms": 1e-3}),
    "speed": (
        ("velocity", "speed", "vehicle speed"),
        {"km/h": 1 / 3.6, "kmh": 1 / 3.6, "m/s": 1.0, "mps": 1.0, "mph": units.mph_to_mps(1.0)},
    ),
    "height": (("elevation", "height", "altitude"), {"m": 1.0, "ft": 0.3048}),
    "voltage": (("battery voltage", "voltage"), {"v": 1.0}),
    "current": (("battery current", "current"), {"a": 1.0}),
    "soc": (("soc", "state of charge"), {"%": 1.0, "pct": 1.0}),
    "heater": (("heating power can", "heater power", "heating power"), {"kw": 1000.0, "w": 1.0}),
    "aircon": (("aircon power", "a/c power", "ac power", "air conditioning power"), {"kw": 1000.0, "w": 1.0}),
    "ambient": (("ambient temperature",), CELSIUS),
    "battery_temperature": (("battery temperature",), CELSIUS),
    "aux": ((), {"kw": 1000.0, "w": 1.0}),  # a load named by --aux (aux_1, aux_2, ...: summed)
}
# evsim's own column names: name -> (channel, unit)
OWN_COLUMNS = {
    "time_s": ("time", "s"), "speed_kmh": ("speed", "km/h"), "speed_mps": ("speed", "m/s"),
    "speed_mph": ("speed", "mph"), "elevation_m": ("height", "m"), "battery_voltage_v": ("voltage", "v"),
    "battery_current_a": ("current", "a"), "soc_pct": ("soc", "%"), "heater_power_w": ("heater", "w"),
    "aircon_power_w": ("aircon", "w"), "ambient_c": ("ambient", "c"), "battery_temperature_c":
    ("battery_temperature", "c"),
}  # fmt: skip
REQUIRED = ("time", "speed")
AUX_CHANNELS = ("heater", "aircon")  # the auxiliary loads a header names; --aux adds aux_1, aux_2, ...
# a channel as the cycle CSV's measured column (cycles.MEASURED_COLUMNS)
MEASURED_OF = {"voltage": "measured_voltage_v", "current": "measured_current_a", "soc": "measured_soc_pct",
               "ambient": "measured_ambient_c", "battery_temperature": "measured_battery_c"}  # fmt: skip
_HEADER_UNIT = re.compile(r"^\s*(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]\s*$")


@dataclass(frozen=True)
class DriveLog:
    """A logged drive's channels at its own rate, in SI (current: discharge positive), and what
    was found on the way (``columns``: channel -> the header cell it was read from)."""

    source: str
    time_s: np.ndarray
    channels: dict[str, np.ndarray]
    columns: dict[str, str]
    notes: tuple[str, ...]
    sign_rule: str = ""
    lines: np.ndarray | None = None  # each sample's line in the file

    def terminal_energy_j(self) -> np.ndarray | None:
        """The running integral of V I at each sample from the first, each sample's power over the
        interval ending at it (discharge positive)  [J]; None without voltage and current."""
        if "voltage" not in self.channels or "current" not in self.channels:
            return None
        power_w = self.channels["voltage"] * self.channels["current"]
        return np.concatenate(([0.0], np.cumsum(power_w[1:] * np.diff(self.time_s))))


@dataclass(frozen=True)
class ColumnChoice:
    """A ``--speed COLUMN[:UNIT]``-style option: which header cell a channel is read from."""

    channel: str
    column: str
    unit: str | None = None


def _units_of(channel: str) -> dict[str, float]:
    return CHANNELS["aux" if channel.startswith("aux_") else channel][1]


def parse_choice(channel: str, text: str) -> ColumnChoice:
    """``COLUMN`` or ``COLUMN:UNIT`` (a unit the channel knows) as a ColumnChoice."""
    head, _, tail = text.rpartition(":")
    if head and tail.strip().lower() in _units_of(channel):
        return ColumnChoice(channel, head.strip(), tail.strip().lower())
    return ColumnChoice(channel, text.strip(), None)


def drive_file_kind(path: Path) -> str | None:
    """What a file holds, from its head: "log" (a vehicle log: a battery channel in its header, or
    gzipped), "cycle" (a cycle a vehicle log was imported into: it has measured columns), or None
    (anything else: a GPX track, a position log; a path that is no regular file is left to the
    reader to refuse)."""
    if _is_gpx(path) or not path.is_file():
        return None
    if path.name.lower().endswith(".gz"):  # only a vehicle log is read gzipped
        return "log"
    header = _header_line(path)
    if header is None:
        return None
    cells = _split(header)
    if "measured_energy_j" in [cell.strip() for cell in cells]:
        return "cycle"
    return "log" if any(_channel_of(cell)[0] in ("voltage", "current") for cell in cells) else None


def is_drive_log(path: Path, choices: list[ColumnChoice]) -> bool:
    """Whether ``path`` is read as a vehicle log (this module) rather than a position log or a GPX
    track (``tracks``): a column mapping was given, or it is one (:func:`drive_file_kind`)."""
    return bool(choices) or drive_file_kind(path) == "log"


def _is_gpx(path: Path) -> bool:
    name = path.name.lower()
    return name.endswith(".gpx") or name.endswith(".gpx.gz")


HEAD_BYTES = 65_536  # a header of a few hundred columns fits


def _header_line(path: Path) -> str | None:
    """The first line of a log that is not a comment, from its head (gunzipped if gzip); None if
    the head holds none."""
    try:
        with open(path, "rb") as file:
            raw = file.read(HEAD_BYTES)
        if raw[:2] == b"\x1f\x8b":
            with gzip.open(path, "rb") as file:
                raw = file.read(HEAD_BYTES)
    except (OSError, EOFError, zlib.error):
        return None
    text = _decoded(raw)
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    return lines[0] if lines else None


def _decoded(raw: bytes) -> str:
    """UTF-8 (a byte-order mark dropped) or else Latin-1 (every byte is a Latin-1 character: TU
    Munich's files)."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def _log_text(path: Path) -> str:
    """The whole log as text: gunzipped if it is gzip, then :func:`_decoded`."""
    raw = read_input(path, MAX_LOG_BYTES, "logged drive", CycleError)
    if raw[:2] == b"\x1f\x8b":
        try:
            with gzip.GzipFile(fileobj=io.BytesIO(raw)) as file:
                raw = file.read(MAX_LOG_BYTES + 1)
        except (OSError, EOFError, zlib.error) as exc:
            raise CycleError(f"{path}: not a readable gzip file ({exc})") from None
        if len(raw) > MAX_LOG_BYTES:
            raise CycleError(f"{path}: more than {MAX_LOG_BYTES} bytes unzipped; evsim reads logs of at most that")
    return _decoded(raw)


def _split(line: str) -> list[str]:
    return next(csv.reader([line], delimiter=";" if ";" in line else ","))


def _channel_of(cell: str) -> tuple[str | None, str | None]:
    """(channel, unit) a header cell names, or (None, None)."""
    own = OWN_COLUMNS.get(cell.strip().lower())
    if own:
        return own
    match = _HEADER_UNIT.match(cell)
    name, unit = (match.group(1), match.group(2)) if match else (cell, None)
    name = " ".join(name.lower().split())
    for channel, (names, _) in CHANNELS.items():
        if name in names:
            return channel, None if unit is None else unit.strip().lower()
    return None, None


def read_drive_log(path: Path, choices: list[ColumnChoice] = (), discharge_current: str = "auto") -> DriveLog:
    """A vehicle log's channels (steps 1-3 of the module docstring)."""
    source = str(path)
    text = _log_text(path)
    numbered = [(n, line) for n, line in enumerate(text.splitlines(), start=1)
                if line.strip() and not line.lstrip().startswith("#")]  # fmt: skip
    if len(numbered) < 3:
        raise CycleError(f"{path}: expected a header and at least two rows of a logged drive")
    delimiter = ";" if ";" in numbered[0][1] else ","
    header = next(csv.reader([numbered[0][1]], delimiter=delimiter))
    found = _columns_of(path, header, choices)
    rows = list(csv.reader((line for _, line in numbered[1:]), delimiter=delimiter))
    cells = {channel: [row[j] if j < len(row) else "" for row in rows] for channel, (j, _, _) in found.items()}
    line_of = np.array([n for n, _ in numbered[1:]])  # each row's line in the file
    values = {channel: _numbers(path, cells[channel], header[j], line_of) for channel, (j, _, _) in found.items()}
    notes: list[str] = []
    required_ok = np.isfinite(values["time"]) & np.isfinite(values["speed"])
    if not required_ok.any():
        raise CycleError(f"{path}: no row has both a time and a speed")
    first, last = np.flatnonzero(required_ok)[[0, -1]]
    trimmed = first + (len(rows) - 1 - last)
    if trimmed:
        notes.append(f"{source}: {trimmed} row(s) at the ends without a time or a speed trimmed")
    keep = np.zeros(len(rows), dtype=bool)
    keep[first : last + 1] = required_ok[first : last + 1]
    inside = int((last + 1 - first) - keep[first : last + 1].sum())
    if inside:
        where = int(line_of[first + np.argmax(~keep[first : last + 1])])
        notes.append(f"{source}: {inside} row(s) without a time or a speed dropped (the first: row {where})")
    values = {channel: v[keep] for channel, v in values.items()}
    line_of = line_of[keep]
    time_s = values["time"]
    back = np.flatnonzero(np.diff(time_s) < 0)
    if back.size:
        raise CycleError(f"{path}: row {line_of[back[0] + 1]}: its time is {time_s[back[0]] - time_s[back[0] + 1]:g} s "
                         "before the row before it")  # fmt: skip
    distinct = np.concatenate(([True], np.diff(time_s) > 0))
    if not distinct.all():
        notes.append(f"{source}: {int((~distinct).sum())} row(s) repeating the time before them dropped")
        values, line_of = {channel: v[distinct] for channel, v in values.items()}, line_of[distinct]
    channels, columns = {}, {}
    for channel, v in values.items():
        unit_factor = found[channel][2]
        column = header[found[channel][0]].strip()
        missing = ~np.isfinite(v)
        if missing.any():
            if missing.mean() > MOST_EMPTY_FRAC or missing.all():
                notes.append(f"{source}: column '{column}' is empty in {int(missing.sum())} of {len(v)} rows: left out")
                continue
            notes.append(f"{source}: column '{column}' is empty in {int(missing.sum())} row(s) (the first: row "
                         f"{line_of[np.argmax(missing)]}): read between the rows that have it")  # fmt: skip
            v = np.interp(values["time"], values["time"][~missing], v[~missing])
        channels[channel], columns[channel] = v * unit_factor, column
    time_s = channels.pop("time")
    sign_rule = ""
    if "current" in channels:
        sign, sign_rule = _discharge_sign(path, time_s, channels, discharge_current)
        channels["current"] = sign * channels["current"]
    ignored = len(header) - len(found)
    if ignored:
        notes.append(f"{source}: {ignored} column(s) of no channel evsim reads ignored")
    return DriveLog(source, time_s - time_s[0], channels, columns, tuple(notes), sign_rule, line_of)


def _columns_of(path: Path, header: list[str], choices) -> dict[str, tuple[int, str, float]]:
    """channel -> (column index, unit, factor to SI): the options' columns, then the header's own."""
    stripped = [cell.strip() for cell in header]
    found: dict[str, tuple[int, str, float]] = {}
    for choice in choices:
        option = "aux" if choice.channel.startswith("aux_") else choice.channel.replace("_", "-")
        if choice.column not in stripped:
            first = ", ".join(repr(c) for c in stripped[:6])
            raise CycleError(f"{path}: --{option} '{choice.column}': no such column (the header has "
                             f"{len(header)}: {first}...)")  # fmt: skip
        j = stripped.index(choice.column)
        unit = choice.unit or _bracket_unit(header[j]) or _channel_of(header[j])[1]
        found[choice.channel] = (j, *_unit_factor(path, choice.channel, unit, header[j]))
    taken = {j for j, _, _ in found.values()}
    for j, cell in enumerate(header):
        channel, unit = _channel_of(cell)
        if channel is None or channel in found or j in taken:
            continue
        found[channel] = (j, *_unit_factor(path, channel, unit, cell))
    for channel in REQUIRED:
        if channel not in found:
            raise CycleError(f"{path}: no {channel} column found (expected e.g. "
                             f"'{CHANNELS[channel][0][0].title()} [{next(iter(CHANNELS[channel][1]))}]', or name it "
                             f"with --{channel} COLUMN:UNIT)")  # fmt: skip
    return found


def _bracket_unit(cell: str) -> str | None:
    match = _HEADER_UNIT.match(cell)
    return match.group(2).strip().lower() if match else None


def _unit_factor(path: Path, channel: str, unit: str | None, cell: str) -> tuple[str, float]:
    known = _units_of(channel)
    if unit is None:
        option = "aux" if channel.startswith("aux_") else channel.replace("_", "-")
        raise CycleError(f"{path}: column '{cell.strip()}': no unit in its name; give it as "
                         f"--{option} '{cell.strip()}:{next(iter(known))}'")  # fmt: skip
    if unit not in known:
        raise CycleError(f"{path}: column '{cell.strip()}': unit '{unit}' is not one of {', '.join(known)} "
                         f"for the {channel.replace('_', ' ')}")  # fmt: skip
    return unit, known[unit]


def _numbers(path: Path, cells: list[str], column: str, line_of: np.ndarray) -> np.ndarray:
    """A column's cells as floats, an empty cell NaN; a cell that is not a finite number refused."""
    stripped = [cell.strip() for cell in cells]
    try:
        values = np.array([float(c) if c else np.nan for c in stripped])
        written = np.array([bool(c) for c in stripped])
        if np.all(np.isfinite(values) | ~written):
            return values
    except ValueError:
        pass
    for i, cell in enumerate(stripped):
        try:
            if cell and not np.isfinite(float(cell)):
                raise ValueError
        except ValueError:
            raise CycleError(
                f"{path}: row {line_of[i]}: {column.strip()}: expected a finite number (got {cell!r})"
            ) from None
    raise AssertionError("a column that parses cell by cell parsed at once")


def _discharge_sign(path: Path, time_s: np.ndarray, channels: dict, given: str) -> tuple[float, str]:
    """(+1 or -1: what turns the log's current into evsim's, discharge positive; how it was decided)."""
    if given in ("positive", "negative"):
        return (1.0 if given == "positive" else -1.0), f"discharge {given} in the log (as given)"
    current = channels["current"]
    speed = channels["speed"]
    acceleration = np.gradient(speed, time_s)
    pulling = (acceleration > SIGN_ACCELERATION_MPS2) & (speed > units.kmh_to_mps(SIGN_SPEED_KMH))
    if pulling.sum() >= SIGN_MIN_SAMPLES:
        median_a = float(np.median(current[pulling]))
        if median_a != 0.0:
            sign = 1.0 if median_a > 0 else -1.0
            word = "positive" if sign > 0 else "negative"
            return sign, (f"discharge {word} in the log (decided: the median current while accelerating, "
                          f"{int(pulling.sum())} samples, is {median_a:+.1f} A)")  # fmt: skip
    if "voltage" in channels:
        net_j = float(np.sum(channels["voltage"][1:] * current[1:] * np.diff(time_s)))
        if net_j != 0.0:
            sign = 1.0 if net_j > 0 else -1.0
            return sign, (f"discharge {'positive' if sign > 0 else 'negative'} in the log (decided: the drive's net "
                          "energy, too few accelerations to tell)")  # fmt: skip
    raise CycleError(f"{path}: cannot tell the current's sign from the drive; give --discharge-current "
                     "positive or negative")  # fmt: skip


@dataclass(frozen=True)
class ImportedDrive:
    """A logged drive as a cycle with its measurements, and what the import found."""

    imported: tracks.ImportedTrack
    log: DriveLog
    aux_from: tuple[str, ...]  # the log's auxiliary channels in the cycle's aux_power_w
    left_out: tuple[str, ...]

    @property
    def cycle(self) -> DriveCycle:
        return self.imported.cycle

    def summary_rows(self) -> list[tuple[str, str]]:
        rows = self.imported.summary_rows()
        log = self.log
        rows.append(("channels read", ", ".join(f"{c} ({log.columns[c]})" for c in log.columns)))
        measured = sorted(set(MEASURED_OF) & set(log.channels)) + (["energy"] if "voltage" in log.channels
                                                                   and "current" in log.channels else [])  # fmt: skip
        rows.append(("measured channels in the cycle", ", ".join(measured) or "none"))
        if log.sign_rule:
            rows.append(("battery current", log.sign_rule))
        energy_j = log.terminal_energy_j()
        if energy_j is not None:
            rows.append(("terminal energy, measured", f"{energy_j[-1] / units.J_PER_KWH:.4f} kWh"))
        aux = " + ".join(f"{c} ({log.columns[c]})" for c in self.aux_from) or "none"
        rows.append(("aux_power_w", aux + (f"; left out: {', '.join(self.left_out)}" if self.left_out else "")))
        return rows


def drive_to_cycle(log: DriveLog, name: str, smooth_m: float = tracks.SMOOTH_M, smooth_s: float = 0.0,
                   leave_out: tuple[str, ...] = ()) -> ImportedDrive:  # fmt: skip
    """A logged drive as a cycle with its measured columns (steps 4-5 of the module docstring)."""
    points = tracks.checked_points(log.source, log.time_s, None, log.channels["speed"], log.channels.get("height"),
                                   list(log.notes), lambda i: f"row {log.lines[i]}")  # fmt: skip
    if len(points.time_s) != len(log.time_s):  # no positions, times distinct: every sample kept
        raise AssertionError("checked_points dropped samples of a log without positions")
    imported = tracks.track_to_cycle(points, name, smooth_m, smooth_s)
    cycle = imported.cycle
    notes = list(imported.notes)
    loads = [c for c in log.channels if c in AUX_CHANNELS or c.startswith("aux_")]
    faulty = [c for c in loads if c in AUX_CHANNELS and c not in leave_out and _reads_more_than_battery(log, c, notes)]
    aux_from = tuple(c for c in loads if c not in leave_out and c not in faulty)
    left_out = tuple(c for c in loads if c in leave_out or c in faulty)
    aux_w = None
    if aux_from:
        samples_w = sum(log.channels[c] for c in aux_from)
        negative = int((samples_w < 0).sum())
        if negative:
            notes.append(f"{log.source}: {negative} sample(s) of a negative auxiliary power read as 0 W")
        aux_w = np.minimum(np.interp(cycle.time_s, log.time_s, np.maximum(samples_w, 0.0)), MAX_AUX_POWER_W)
    measured = {MEASURED_OF[c]: np.interp(cycle.time_s, log.time_s, v) for c, v in log.channels.items()
                if c in MEASURED_OF}  # fmt: skip
    energy_j = log.terminal_energy_j()
    if energy_j is not None:
        measured["measured_energy_j"] = np.interp(cycle.time_s, log.time_s, energy_j)
    assert set(measured) <= set(MEASURED_COLUMNS)
    ambient_c = _outside_air_c(log.source, measured.get("measured_ambient_c"), notes)
    cycle = replace(cycle, aux_power_w=aux_w, ambient_c=ambient_c, measured=measured or None, notes=tuple(notes))
    return ImportedDrive(replace(imported, cycle=cycle, notes=tuple(notes)), log, aux_from, left_out)


def _outside_air_c(source: str, measured_c: np.ndarray | None, notes: list[str]) -> np.ndarray | None:
    """The log's measured ambient as the cycle's own outside air (``ambient_c``, which the
    thermal kinds take), within the range the column accepts (a sample beyond it clipped, and
    said); None for a log without one."""
    if measured_c is None:
        return None
    low_c, high_c = COLUMN_RANGES["ambient_c"]
    outside = int(((measured_c < low_c) | (measured_c > high_c)).sum())
    if outside:
        notes.append(f"{source}: {outside} sample(s) of the ambient beyond {low_c:g} to {high_c:g} C held at the bound")
    return np.clip(measured_c, low_c, high_c)


def _reads_more_than_battery(log: DriveLog, channel: str, notes: list[str]) -> bool:
    """Whether a header's auxiliary channel reads more than the battery delivers while the car
    stands (median over the samples at rest; then nothing but the auxiliaries draws on it): a
    faulty channel, left out with a note (``--aux COLUMN`` takes it anyway)."""
    if "voltage" not in log.channels or "current" not in log.channels:
        return False
    at_rest = log.channels["speed"] == 0.0
    if at_rest.sum() < STANDSTILL_SAMPLES:
        return False
    battery_w = float(np.median((log.channels["voltage"] * log.channels["current"])[at_rest]))
    load_w = float(np.median(log.channels[channel][at_rest]))
    if load_w <= battery_w + AUX_EXCESS_W:
        return False
    column = log.columns[channel]
    notes.append(f"{log.source}: {channel} ({column}) reads {load_w / 1000:.2f} kW at rest, more than the battery "
                 f"delivers then ({battery_w / 1000:.2f} kW, the medians of {int(at_rest.sum())} samples): a faulty "
                 f"channel, left out of aux_power_w (--aux '{column}' takes it anyway)")  # fmt: skip
    return True


def log_stem(path: Path) -> str:
    """A log's name without its suffixes (``TripA01.csv.gz`` -> ``TripA01``)."""
    name = path.name[:-3] if path.name.lower().endswith(".gz") else path.name
    return Path(name).stem


def import_log(path: Path, name: str, choices: list[ColumnChoice] = (), discharge_current: str = "auto",
               smooth_m: float = tracks.SMOOTH_M, smooth_s: float = 0.0, leave_out: tuple[str, ...] = ()):  # fmt: skip
    """What ``evsim cycles import`` makes of a file: a vehicle log's ImportedDrive, or a GPS
    track's (GPX, or a CSV of positions) ImportedTrack."""
    if is_drive_log(path, choices):
        log = read_drive_log(path, choices, discharge_current)
        return drive_to_cycle(log, name, smooth_m, smooth_s, leave_out)
    return tracks.track_to_cycle(tracks.read_track(path), name, smooth_m, smooth_s)


def drive_cycle_of(path: Path, smooth_m: float = tracks.SMOOTH_M, smooth_s: float = 0.0) -> DriveCycle:
    """The cycle ``evsim cycles import LOG`` writes for a logged drive or a GPS track, with its
    defaults (or these smoothing windows, its ``--smooth-m`` and ``--smooth-s``), as ``--cycle``
    reads it back (through the CSV text, so that number for number it is the same cycle whether
    it is run from the file or straight from the log); a cycle imported already is read as it is."""
    kind = drive_file_kind(path)
    if kind == "cycle":
        return load_cycle_csv(path)
    name = log_stem(path)
    target = Path(f"{name}-cycle.csv")
    imported = import_log(path, name, smooth_m=smooth_m, smooth_s=smooth_s)
    return parse_cycle_text(target, tracks.cycle_csv(imported, path.name, target), name)


def drives_in(paths: list[Path]) -> tuple[list[Path], list[str]]:
    """The logged drives among ``paths`` (files, or folders: their ``*.csv`` and ``*.csv.gz``, in
    name order) and a note for each file of a folder that is no vehicle log (skipped); a file
    given by name is read as one whatever it holds."""
    drives, notes = [], []
    for path in paths:
        if not path.is_dir():
            drives.append(path)
            continue
        found = sorted(p for p in path.iterdir() if p.is_file() and p.name.lower().endswith((".csv", ".csv.gz")))
        for candidate in found:
            if drive_file_kind(candidate) is not None:
                drives.append(candidate)
            else:
                notes.append(f"{candidate}: no battery voltage or current column: not a logged drive, skipped")
        if not found:
            raise CycleError(f"{path}: no .csv or .csv.gz file in the folder")
    return drives, notes
