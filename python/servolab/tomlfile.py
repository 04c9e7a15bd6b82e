"""The TOML files servolab reads (regression cases, sweeps, the FMU manifest): one reader,
so that every one of them fails the same way, naming the file and, for a syntax error, the line."""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .errors import ConfigurationError, ServoLabError

__all__ = ["read_toml"]


def _configuration_error(path: Path, message: str) -> ServoLabError:
    return ConfigurationError(f"{path}: {message}", name=str(path))


def read_toml(path: Path, what: str,
              error: Callable[[Path, str], ServoLabError] = _configuration_error
              ) -> tuple[str, dict[str, Any]]:
    """The text and the tables of the TOML file `path`.

    Parameters
    ----------
    path : pathlib.Path
        The file.
    what : str
        What it is ("cases file", "sweep file", "manifest"), for the messages.
    error : callable, optional
        ``error(path, message)`` makes the exception to raise; default a
        :class:`~servolab.errors.ConfigurationError` prefixed with the path.

    Returns
    -------
    text : str
        The file's text (for line numbers of later errors).
    data : dict
        Its tables.

    Raises
    ------
    ServoLabError
        The file cannot be read, or is not valid TOML (tomllib's message gives
        the line and column).
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise error(path, f"cannot read the {what}: {getattr(exc, 'strerror', None) or exc}") from None
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(path, f"TOML syntax error in the {what}: {exc}") from None
