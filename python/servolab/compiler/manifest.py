"""``servolab build``: export the plants listed in ``fmus/manifest.toml``.

The manifest lists the models to export::

    [[fmu]]
    model = "ServoLab.Plants.VoltageDrive"
    path = "../modelica/ServoLab"      # relative to the manifest

An FMU is rebuilt only when its inputs changed: the Modelica sources under
``path``, the model name, and servolab's own compiler and runtime.  A hash
of those inputs is stored in the FMU (``resources/build-inputs.txt``).
"""

import zipfile
from pathlib import Path

from ..errors import ModelError
from ..tomlfile import read_toml
from .packaging import build_fmu, inputs_digest, model_identifier

__all__ = ["build_all", "find_manifest", "read_manifest", "BuildTarget"]

MANIFEST_NAME = "manifest.toml"


class BuildTarget:
    """One FMU to export: the qualified `model` found under `path`.

    Parameters
    ----------
    model : str
        Qualified model name.
    path : str or pathlib.Path
        The ``.mo`` file or package directory it is built from.
    """

    def __init__(self, model, path):
        self.model = model
        self.path = Path(path)

    @property
    def fmu_name(self):
        return model_identifier(self.model) + ".fmu"

    def __repr__(self):
        return f"BuildTarget({self.model!r}, {str(self.path)!r})"


def find_manifest(start=None):
    """Find ``fmus/manifest.toml`` (or ``manifest.toml``) in `start` or one of its parents.

    Parameters
    ----------
    start : str or pathlib.Path, optional
        Where the search starts; default the working directory.

    Returns
    -------
    pathlib.Path
        The manifest file.

    Raises
    ------
    ModelError
        If there is none.
    """
    here = Path(start or Path.cwd()).resolve()
    for folder in [here] + list(here.parents):
        for candidate in (folder / "fmus" / MANIFEST_NAME, folder / MANIFEST_NAME):
            if candidate.is_file():
                return candidate
    raise ModelError(f"no fmus/{MANIFEST_NAME} found in {here} or its parents")


def read_manifest(manifest):
    """The FMUs a manifest file lists.

    Parameters
    ----------
    manifest : str or pathlib.Path
        A TOML file with ``[[fmu]]`` entries of ``model`` and ``path``
        (relative to the manifest).

    Returns
    -------
    list of BuildTarget
        In the order of the file, with resolved paths.

    Raises
    ------
    ModelError
        For a file that cannot be read or is not valid TOML, an entry without
        ``model`` or ``path``, or no entries.
    """
    manifest = Path(manifest)
    _, data = read_toml(manifest, "manifest", lambda path, message: ModelError(message, path))
    targets = []
    for k, entry in enumerate(data.get("fmu", []), 1):
        if not isinstance(entry, dict) or "model" not in entry or "path" not in entry:
            raise ModelError(f"entry {k} of [[fmu]] needs 'model' and 'path'", manifest)
        targets.append(BuildTarget(entry["model"], (manifest.parent / entry["path"]).resolve()))
    if not targets:
        raise ModelError("the manifest lists no [[fmu]] entries", manifest)
    return targets


def _inputs_digest(target):
    return inputs_digest(target.path, target.model)


def _stored_digest(fmu):
    try:
        with zipfile.ZipFile(fmu) as zf:
            return zf.read("resources/build-inputs.txt").decode()
    except (OSError, KeyError, zipfile.BadZipFile):
        return None


def build_all(manifest=None, force=False, log=print):
    """Build every FMU of the manifest next to it, skipping those that are up to date.

    Parameters
    ----------
    manifest : str or pathlib.Path, optional
        The manifest; found with :func:`find_manifest` if omitted.
    force : bool
        Rebuild even if the inputs did not change.
    log : callable
        Receives one line per FMU.

    Returns
    -------
    list of pathlib.Path
        The FMUs (built or up to date).
    """
    manifest = Path(manifest) if manifest else find_manifest()
    out_dir = manifest.parent
    paths = []
    for target in read_manifest(manifest):
        fmu = out_dir / target.fmu_name
        digest = _inputs_digest(target)
        if not force and fmu.exists() and _stored_digest(fmu) == digest:
            log(f"{fmu} is up to date")
        else:
            build_fmu(target.path, target.model, out_dir, stamp=digest)
            log(f"built {fmu}")
        paths.append(fmu)
    return paths
