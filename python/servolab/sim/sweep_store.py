"""The on-disk store of a sweep: one file per finished point, written atomically.

Layout of a store directory::

    sweep.json            the sweep's description: case fingerprint (FMU hash, ...),
                          points, seed; written once when the sweep starts
    points/000017.json    the record of point 17 (axis values, seed, metrics,
                          status, error, seconds), written when it finishes
    arrays/000017.npz     arrays the case returned for point 17 (kept traces)
    results.csv           the table, rewritten at the end of every run
    results.parquet       the same table (pyarrow)

Every file is written to a temporary name in the same directory and renamed
into place (``os.replace``), and a point's arrays before its record: a point
is done exactly when its record exists, and a ``kill -9`` at any moment leaves
either no record or a complete one.  Records are JSON with Python's ``repr``
of floats, so every value reads back bit for bit (NaN and infinities
included).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigurationError

__all__ = ["SweepStore"]

_FORMAT = 1


def _atomic_write(path: Path, write) -> None:
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _differences(old, new):
    keys = sorted(set(old) | set(new))
    return [k for k in keys if old.get(k) != new.get(k)]


class SweepStore:
    """A sweep's directory of per-point records (see the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The directory (created if missing).
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.points_dir = self.path / "points"
        self.arrays_dir = self.path / "arrays"

    @property
    def spec_file(self) -> Path:
        """``sweep.json``."""
        return self.path / "sweep.json"

    def exists(self) -> bool:
        """True if the directory holds a sweep (its ``sweep.json``)."""
        return self.spec_file.is_file()

    def spec(self) -> dict[str, Any]:
        """The recorded description of the sweep."""
        try:
            return json.loads(self.spec_file.read_text())["spec"]
        except (OSError, ValueError, KeyError) as exc:
            raise ConfigurationError(f"{self.spec_file}: not a servolab sweep store ({exc})",
                                     name=str(self.spec_file)) from exc

    def open(self, spec: dict[str, Any], resume: bool = True, fresh: bool = False) -> None:
        """Start a new store, or check that an existing one is of the same sweep.

        Parameters
        ----------
        spec : dict
            The sweep's JSON-able description (case fingerprint, points, seed).
        resume : bool
            Continue an existing store of the same sweep; False: refuse an
            existing non-empty store.
        fresh : bool
            Remove an existing store's contents and start over.

        Raises
        ------
        ConfigurationError
            The store holds a different sweep (naming what differs), or holds
            points and `resume` is False.
        """
        if self.exists() and fresh:
            self.clear()
        if self.exists():
            old = self.spec()
            new = json.loads(json.dumps(spec))
            if old != new:
                what = ", ".join(_differences(old, new))
                detail = ""
                if "case" in what and isinstance(old.get("case"), dict):
                    detail = " (case: " + ", ".join(_differences(old["case"], new["case"])) + ")"
                raise ConfigurationError(
                    f"{self.path} holds a different sweep: {what} differ{detail}; use another "
                    f"store directory, or start this one over (fresh=True, --fresh)",
                    name=str(self.path))
            if not resume and self.done():
                raise ConfigurationError(
                    f"{self.path} already holds {len(self.done())} finished points of this "
                    f"sweep; resume it (--resume) or start it over (--fresh)", name=str(self.path))
            self._remove_temporaries()
            return
        self.points_dir.mkdir(parents=True, exist_ok=True)
        self.arrays_dir.mkdir(parents=True, exist_ok=True)
        body = json.dumps({"format": _FORMAT, "spec": spec}, indent=1).encode()
        _atomic_write(self.spec_file, lambda f: f.write(body))

    def clear(self) -> None:
        """Remove the store's files (the directory itself stays)."""
        for sub in (self.points_dir, self.arrays_dir):
            shutil.rmtree(sub, ignore_errors=True)
        for name in ("sweep.json", "results.csv", "results.parquet"):
            try:
                (self.path / name).unlink()
            except FileNotFoundError:
                pass

    def _remove_temporaries(self):
        for d in (self.path, self.points_dir, self.arrays_dir):
            for tmp in d.glob(".tmp-*"):
                tmp.unlink(missing_ok=True)

    def done(self) -> set[int]:
        """Indices of the points with a record."""
        if not self.points_dir.is_dir():
            return set()
        return {int(p.stem) for p in self.points_dir.glob("[0-9]*.json")}

    def write(self, record: dict[str, Any]) -> None:
        """Write one finished point (its arrays first, then its record), atomically.

        Parameters
        ----------
        record : dict
            ``index``, ``point``, ``seed``, ``status``, ``error``, ``seconds``,
            ``metrics`` and optionally ``arrays`` (dict of numpy arrays).
        """
        index = int(record["index"])
        arrays = record.get("arrays") or {}
        if arrays:
            _atomic_write(self.arrays_dir / f"{index:06d}.npz",
                          lambda f: np.savez(f, **arrays))
        body = {k: v for k, v in record.items() if k != "arrays"}
        body["has_arrays"] = bool(arrays)
        data = json.dumps(body).encode()
        _atomic_write(self.points_dir / f"{index:06d}.json", lambda f: f.write(data))

    def read(self, index: int) -> dict[str, Any]:
        """The record of point `index` (arrays loaded).

        Parameters
        ----------
        index : int
            The point's index.

        Returns
        -------
        dict
        """
        record = json.loads((self.points_dir / f"{index:06d}.json").read_text())
        if record.pop("has_arrays", False):
            with np.load(self.arrays_dir / f"{index:06d}.npz", allow_pickle=False) as z:
                record["arrays"] = {k: z[k] for k in z.files}
        return record

    def discard(self, index: int) -> None:
        """Remove the record of point `index` (to run it again).

        Parameters
        ----------
        index : int
            The point's index.
        """
        (self.points_dir / f"{index:06d}.json").unlink(missing_ok=True)
        (self.arrays_dir / f"{index:06d}.npz").unlink(missing_ok=True)

    def write_table(self, table: Any) -> None:
        """Write ``results.csv`` and ``results.parquet`` (atomically).

        Parameters
        ----------
        table : pandas.DataFrame
            The sweep's table.
        """
        flat = table.copy()
        flat.attrs = {}
        _atomic_write(self.path / "results.csv",
                      lambda f: f.write(flat.to_csv(float_format="%.17g").encode()))
        _atomic_write(self.path / "results.parquet", lambda f: flat.to_parquet(f))
