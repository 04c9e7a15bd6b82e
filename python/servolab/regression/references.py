"""Reference traces: CSV files with ``#`` provenance lines.

Format (the FMI cross-check CSV that :func:`fmpy.util.write_csv` writes and
:class:`~servolab.CosimResult.to_csv` writes, preceded by comment lines)::

    # servolab regression reference
    # case: VoltageDrive_step
    # kind: independent
    # source: closed form: matrix exponential of the linear motor ODE (regression/generate_references.py)
    # model: ServoLab.Plants.VoltageDrive
    # fmu_sha256: ...
    # settings: stop_time=0.1 output_interval=0.0002 start_values={'u': 12.0}
    "time","i","w_m"
    0,0,0
    ...

Every ``# key: value`` line is provenance (:attr:`Reference.provenance`, in
file order).  ``kind`` is ``independent`` (closed form, scipy on the model
equations, rumoca's simulator: never overwritten by a servolab run without
``force``) or ``regression`` (recorded from a servolab run, to detect
changes).  After the comment lines the file is exactly what
:func:`fmpy.util.read_csv` reads: a quoted header row with ``time`` first and
``%.17g`` values, so floats round-trip.  An event instant may appear twice
(values before and after).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from ..errors import ConfigurationError

__all__ = ["Reference", "read_reference", "write_reference", "file_sha256",
           "INDEPENDENT", "REGRESSION"]

#: ``kind`` of a reference produced without servolab (closed form, scipy, rumoca).
INDEPENDENT = "independent"
#: ``kind`` of a reference recorded from a servolab run.
REGRESSION = "regression"
_TITLE = "servolab regression reference"


class Reference:
    """A reference trace and its provenance.

    Parameters
    ----------
    time : array_like
        Sample times [s], non-decreasing.
    signals : dict of str to array_like
        Values per signal, each as long as `time`.
    provenance : dict of str to str, optional
        The ``# key: value`` header lines (``kind``, ``source``, ``model``,
        ``fmu_sha256``, ``settings``, ...), in order.
    path : pathlib.Path, optional
        The file it was read from.

    Attributes
    ----------
    kind : str
        ``provenance["kind"]`` (``"regression"`` if missing).
    """

    def __init__(self, time, signals, provenance=None, path=None):
        self.time = np.asarray(time, dtype=float)
        self.signals = {name: np.asarray(v, dtype=float) for name, v in signals.items()}
        self.provenance = dict(provenance or {})
        self.path = None if path is None else Path(path)

    @property
    def kind(self) -> str:
        return self.provenance.get("kind", REGRESSION)

    @property
    def independent(self) -> bool:
        return self.kind == INDEPENDENT

    def __getitem__(self, name):
        return self.time if name == "time" else self.signals[name]

    def __repr__(self):
        return (f"<Reference {self.path or ''} {self.kind}, {len(self.time)} rows, "
                f"signals {list(self.signals)}>")


def file_sha256(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes, in hex.

    Parameters
    ----------
    path : str or pathlib.Path
        The file (e.g. an FMU).

    Returns
    -------
    str
    """
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def read_reference(path: str | os.PathLike) -> Reference:
    """Read a reference CSV (``#`` provenance lines, header row, numbers).

    Parameters
    ----------
    path : str or pathlib.Path
        The CSV file.

    Returns
    -------
    Reference

    Raises
    ------
    ConfigurationError
        The file is missing, has no ``time`` column first, a row of the wrong
        length, a value that is not a number, or decreasing times; the
        message names the file and line.
    """
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise ConfigurationError(f"{path}: cannot read the reference: {exc.strerror}",
                                 name=str(path)) from None
    provenance = {}
    n = 0
    while n < len(lines) and lines[n].startswith("#"):
        key, sep, value = lines[n][1:].strip().partition(":")
        if sep:
            provenance[key.strip()] = value.strip()
        n += 1
    if n == len(lines):
        raise ConfigurationError(f"{path}: no header row after the comment lines", name=str(path))
    names = [c.strip().strip('"') for c in lines[n].split(",")]
    if names[0] != "time":
        raise ConfigurationError(f"{path}:{n + 1}: the first column must be 'time', got {names[0]!r}",
                                 name=str(path))
    rows = []
    for number, line in enumerate(lines[n + 1:], n + 2):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != len(names):
            raise ConfigurationError(f"{path}:{number}: {len(cells)} values, the header has "
                                     f"{len(names)}", name=str(path))
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise ConfigurationError(f"{path}:{number}: not a number in {line!r}",
                                     name=str(path)) from None
    if not rows:
        raise ConfigurationError(f"{path}: no data rows", name=str(path))
    data = np.array(rows)
    bad = np.flatnonzero(np.diff(data[:, 0]) < 0)
    if bad.size:
        raise ConfigurationError(f"{path}:{n + 3 + bad[0]}: time decreases", name=str(path))
    return Reference(data[:, 0], {c: data[:, k] for k, c in enumerate(names) if k}, provenance, path)


def write_reference(path: str | os.PathLike, time, signals, provenance) -> Path:
    """Write a reference CSV with its provenance lines (format: see the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The CSV file; its folder is created if missing.
    time : array_like
        Sample times [s].
    signals : dict of str to array_like
        Values per signal, in column order.
    provenance : dict of str to str
        Written as ``# key: value`` lines after the title line; should hold
        at least ``kind`` and ``source``.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ConfigurationError
        A signal's length differs from `time`'s, or a provenance value holds a
        line break.
    """
    path = Path(path)
    time = np.asarray(time, dtype=float)
    columns = [time]
    for name, values in signals.items():
        values = np.asarray(values, dtype=float)
        if values.shape != time.shape:
            raise ConfigurationError(f"{path}: signal {name!r} has {values.size} values for "
                                     f"{time.size} times", name=name)
        columns.append(values)
    lines = [f"# {_TITLE}"]
    for key, value in provenance.items():
        if "\n" in str(value):
            raise ConfigurationError(f"{path}: provenance {key!r} holds a line break", name=key)
        lines.append(f"# {key}: {value}")
    lines.append(",".join(f'"{n}"' for n in ["time", *signals]))
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="\n") as f:
        f.write("\n".join(lines) + "\n")
        np.savetxt(f, np.column_stack(columns), fmt="%.17g", delimiter=",")
    return path
