"""A motor map read from a CSV file beside its config (``motor.map_file``).

The file holds the map in long form, a row a point, under a header that names the kind's value:

    speed_rpm,torque_nm,efficiency_pct     (motor kind efficiency_map)
    speed_rpm,torque_nm,loss_w             (motor kind loss_map)

Rows with a torque >= 0 are the motoring map; rows with a torque < 0, if there are any, the
generating map at the torque's magnitude (the motoring torques mirrored, zero excepted: the zero
torque row serves both). Every speed has a row at every torque, in any order. A line that
starts with ``#`` is a comment (where the map comes from). The file's points become the
motor's ``speed_rpm``, ``torque_nm`` and map fields, validated as if written in the config; the
torque envelope, ``max_torque_nm``, stays in the config, a value per speed of the file.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from evcli.errors import ConfigError
from evcli.inputs.resources import csv_number, csv_rows, read_text

MAX_MAP_BYTES = 5_000_000  # 200 x 200 points x 2 quadrants of ~40 characters is 3.2 MB


def read_map_file(config_path: Path, motor: dict[str, Any], motoring_field: str, generating_field: str) -> dict:
    """The motor block ``motor`` of the config at ``config_path`` with the map of its
    ``map_file`` filled in: speed_rpm, torque_nm, and the kind's ``motoring_field`` (the file's
    value column, ``loss_w`` or ``efficiency_pct``) and ``generating_field``."""
    name = motor["map_file"]
    for field in ("speed_rpm", "torque_nm", motoring_field, generating_field):
        if field in motor:
            raise ConfigError(
                f"{config_path}: motor.{field}: given in the config and by map_file ({name}); give the map one way"
            )
    path = config_path.parent / name
    speeds, torques, values = _read_points(path, motoring_field)
    speeds_rpm = np.unique(speeds)
    motoring_nm = np.unique(torques[torques >= 0.0])
    generating_nm = np.unique(-torques[torques < 0.0])
    expected_nm = motoring_nm[motoring_nm > 0.0]
    if generating_nm.size and (generating_nm.shape != expected_nm.shape or np.any(generating_nm != expected_nm)):
        raise ConfigError(
            f"{path}: the generating torques ({_listed(-generating_nm)}) must mirror the motoring ones "
            f"({_listed(-expected_nm)})"
        )
    grid = {(s, t): v for s, t, v in zip(speeds, torques, values, strict=True)}
    filled = {**motor, "speed_rpm": speeds_rpm.tolist(), "torque_nm": motoring_nm.tolist()}
    filled[motoring_field] = _grid(path, grid, speeds_rpm, motoring_nm, 1.0)
    if generating_nm.size:
        filled[generating_field] = _grid(path, grid, speeds_rpm, motoring_nm, -1.0)
    return filled


def _listed(values: np.ndarray) -> str:
    shown = ", ".join(f"{v:g}" for v in values[:6])
    return shown + (", ..." if values.size > 6 else "")


def _grid(path: Path, grid: dict, speeds_rpm: np.ndarray, torques_nm: np.ndarray, sign: float) -> list[list[float]]:
    """The map's rows, a row per speed and a value per torque (at ``sign`` x torque; the zero
    torque row serves both quadrants)."""
    rows = []
    for rpm in speeds_rpm:
        row = []
        for torque_nm in torques_nm:
            key = (rpm, sign * torque_nm if torque_nm > 0.0 else 0.0)
            if key not in grid:
                raise ConfigError(
                    f"{path}: no point at {rpm:g} rpm, {key[1]:g} N m: a map needs every speed at every torque"
                )
            row.append(grid[key])
        rows.append(row)
    return rows


_COLUMN_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_ ]{0,39}")


def _got(rows) -> str:
    """What a map file's first row holds, for the refusal: shown only if it reads as column names
    (the path is the config's to choose, and may name any file: its content is not echoed)."""
    if not rows:
        return "an empty file"
    cells = rows[0][1]
    if len(cells) <= 6 and all(_COLUMN_NAME.fullmatch(cell) for cell in cells):
        return ",".join(cells)
    return f"a first row of {len(cells)} cell(s) that are not column names"


def _read_points(path: Path, value_column: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The file's points: speeds [rpm], signed torques [N m] and values; errors name file and row."""
    text = read_text(path, MAX_MAP_BYTES, "motor map CSV", ConfigError, encoding="utf-8-sig")
    rows = [(line, [cell.strip() for cell in row]) for line, row in csv_rows(path, text, ConfigError)]
    header = ["speed_rpm", "torque_nm", value_column]
    if not rows or rows[0][1] != header:
        raise ConfigError(f"{path}: expected the header {','.join(header)} of a motor map CSV (got {_got(rows)})")
    body = rows[1:]
    if len(body) < 4:
        raise ConfigError(f"{path}: {len(body)} points; a map needs at least 2 speeds x 2 torques")
    points = np.empty((len(body), 3))
    seen: dict[tuple[float, float], int] = {}
    for i, (line, row) in enumerate(body):
        if len(row) != 3:
            raise ConfigError(f"{path}: row {line}: expected 3 values, got {len(row)}")
        points[i] = [
            csv_number(path, line, column, cell, ConfigError) for column, cell in zip(header, row, strict=True)
        ]
        if points[i, 0] < 0.0:
            raise ConfigError(f"{path}: row {line}: speed_rpm: must be >= 0 (got {row[0]})")
        key = (points[i, 0], points[i, 1])
        if key in seen:
            raise ConfigError(
                f"{path}: row {line}: a second point at {key[0]:g} rpm, {key[1]:g} N m (the first in row {seen[key]})"
            )
        seen[key] = line
    return points[:, 0], points[:, 1], points[:, 2]
