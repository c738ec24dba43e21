"""IMU recordings: reading and checking the CSV files (HAR paper, section 2.1's data)."""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Union

import numpy as np

from ..constants import CHANNELS
from ..errors import Exo2DError

PathLike = Union[str, os.PathLike]


@dataclass
class Recording:
    """The rows of one CSV file."""

    source: str
    """The file it came from."""
    signals: np.ndarray
    """(n, 6) float array of acc_x..gyro_z."""
    subjects: np.ndarray
    """(n,) subject of each row (the file's name when the file has no ``subject`` column)."""
    times: np.ndarray
    """(n,) time of each row (s); row index / rate when the file has no ``time`` column."""
    activities: Optional[np.ndarray] = None
    """(n,) activity label of each row, or None when the file has no ``activity`` column."""

    def __len__(self) -> int:
        return len(self.signals)


MAX_ABS_VALUE = 1e6
"""Largest IMU value accepted (m/s^2 or rad/s): larger ones overflow the features' squares."""
MAX_TIME = 1e9
"""Largest time accepted (s)."""


def _bad_cell(path: str, row: int, column: str, value: str, expected: str) -> Exo2DError:
    shown = "an empty value" if value.strip() == "" else repr(value)
    return Exo2DError(f"{path}: row {row} (line {row + 1}), column {column}: {shown}, expected {expected}")


def read_csv(path: PathLike, rate_hz: float = 50.0, require_activity: bool = True) -> Recording:
    """Read and validate one IMU CSV file.

    Required columns: ``acc_x, acc_y, acc_z, gyro_x, gyro_y, gyro_z`` and, when
    ``require_activity``, ``activity``; optional ``subject`` and ``time``. Raises
    ``Exo2DError`` naming the file, the row (1 = the first data row), its line
    and the column for a missing column, an empty, NaN or infinite value, or text
    in a numeric column.
    """
    path = str(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as handle:  # -sig: Excel's "CSV UTF-8" starts with a BOM
            rows = list(csv.reader(handle))
    except FileNotFoundError:
        raise Exo2DError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise Exo2DError(f"{path}: cannot be read as CSV ({exc})") from None
    if not rows:
        raise Exo2DError(f"{path}: the file is empty, expected a header row with {', '.join(CHANNELS)}")
    while len(rows) > 1 and not any(cell.strip() for cell in rows[-1]):  # blank lines at the end
        rows.pop()
    header = [name.strip() for name in rows[0]]
    for i, name in enumerate(header):
        if name and name in header[:i]:
            raise Exo2DError(f"{path}: column {name!r} appears twice in the header (columns {header.index(name) + 1} "
                             f"and {i + 1}); expected each column once")
    required = list(CHANNELS) + (["activity"] if require_activity else [])
    missing = [name for name in required if name not in header]
    if missing:
        raise Exo2DError(f"{path}: missing column(s) {', '.join(missing)} (the header has: "
                         f"{', '.join(header) or 'nothing'})")
    body = rows[1:]
    if not body:
        raise Exo2DError(f"{path}: no data rows after the header")
    for number, row in enumerate(body, start=1):
        if len(row) != len(header):
            raise Exo2DError(f"{path}: row {number} (line {number + 1}) has {len(row)} values, expected "
                             f"{len(header)} like the header")
    columns = {name: [row[i] for row in body] for i, name in enumerate(header)}

    def numeric(name: str) -> np.ndarray:
        text = columns[name]
        try:
            values = np.array(text, dtype=np.float64)
        except ValueError:
            values = None
        limit = MAX_TIME if name == "time" else MAX_ABS_VALUE
        if values is not None and np.isfinite(values).all() and np.abs(values).max() <= limit:
            return values
        for number, cell in enumerate(text, start=1):  # find the first bad cell
            try:
                value = float(cell)
            except ValueError:
                raise _bad_cell(path, number, name, cell, "a number") from None
            if not math.isfinite(value):
                raise _bad_cell(path, number, name, cell, "a finite number")
            if abs(value) > limit:
                raise _bad_cell(path, number, name, cell, f"a number within +-{limit:g}"
                                + ("" if name == "time" else " (m/s^2 or rad/s)"))
        raise AssertionError("unreachable")

    signals = np.column_stack([numeric(name) for name in CHANNELS])
    activities = None
    if "activity" in header:
        activities = np.array([cell.strip() for cell in columns["activity"]], dtype=object)
        empty = np.flatnonzero(activities == "")
        if len(empty):
            raise _bad_cell(path, int(empty[0]) + 1, "activity", "", "an activity label")
    if "subject" in header:
        subjects = np.array([cell.strip() for cell in columns["subject"]], dtype=object)
        empty = np.flatnonzero(subjects == "")
        if len(empty):
            raise _bad_cell(path, int(empty[0]) + 1, "subject", "", "a subject name")
    else:
        subjects = np.full(len(body), Path(path).stem, dtype=object)
    times = numeric("time") if "time" in header else np.arange(len(body)) / rate_hz
    same_subject = subjects[1:] == subjects[:-1]
    backwards = np.flatnonzero(same_subject & (np.diff(times) <= 0))
    if len(backwards):
        row = int(backwards[0]) + 2
        raise _bad_cell(path, row, "time", columns["time"][row - 1],
                        f"a time after the previous row's {columns['time'][row - 2].strip()} (times must increase)")
    return Recording(path, signals, subjects, times, activities)


SAMPLE = "sample"
"""A DATA argument naming the shipped sample dataset (when no file or folder has that name)."""


def find_csv_files(paths: Iterable[PathLike]) -> List[Path]:
    """CSV files named in ``paths``, folders expanded to the CSV files inside them (sorted).

    The name ``sample`` stands for the shipped sample dataset unless a file or
    folder of that name exists.
    """
    files: List[Path] = []
    for given in paths:
        p = Path(given)
        if str(given) == SAMPLE and not p.exists():
            p = sample_data_dir()
        if p.is_dir():
            found = sorted(f for f in p.rglob("*") if f.is_file() and f.suffix.lower() == ".csv")
            if not found:
                raise Exo2DError(f"{p}: the folder holds no .csv file")
            files += found
        elif p.is_file():
            files.append(p)
        else:
            raise Exo2DError(f"{p}: no such file or folder")
    if not files:
        raise Exo2DError("no data given: name CSV files or folders of them")
    seen: Dict[Path, Path] = {}
    for f in files:
        key = f.resolve()
        if key in seen:
            raise Exo2DError(f"{f}: given twice (also as {seen[key]}); the same windows twice would inflate the "
                             f"cross-validated accuracy")
        seen[key] = f
    return files


def load_recordings(paths: Iterable[PathLike], rate_hz: float = 50.0, require_activity: bool = True) -> List[Recording]:
    """Read every CSV file in ``paths`` (files or folders)."""
    return [read_csv(f, rate_hz=rate_hz, require_activity=require_activity) for f in find_csv_files(paths)]


def sample_data_dir() -> Path:
    """The folder of the sample dataset shipped with exo2d (made by ``exo2d har make-data``)."""
    return Path(__file__).resolve().parent.parent / "data" / "har_sample"
