"""Build an FMU: generate the C sources, compile them, package the zip.

The FMU holds one shared library serving both Model Exchange and
Co-Simulation, and ``sources/`` so it can be compiled on other platforms.
Packaging is deterministic: entries are sorted and carry a fixed
timestamp, and the GUID is a hash of the sources, so the same Modelica
sources give a byte-identical FMU.
"""

import contextlib
import hashlib
import importlib.util
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from .. import __version__
from ..errors import ConfigurationError, ModelError, ToolchainError
from .codegen import c_string, evaluation_plan, generate_config_h, generate_model_c
from .frontend import RUMOCA_VERSION, load_flat_model
from .limits import run_deep
from .model_description import model_description_xml
from .pipeline import compile_flat_model

__all__ = ["build_fmu", "check_out_dir", "inputs_digest", "generate_sources", "RUNTIME_DIR",
           "model_identifier", "platform_folder", "library_version"]

#: The fixed C runtime shipped inside the servolab package.
RUNTIME_DIR = Path(__file__).with_name("runtime")
_RUNTIME_SOURCES = ("fmu.c", "fmi2.c", "solver.c", "linalg.c", "nonlinear.c")
#: The one translation unit (it includes the other .c files): what is compiled and listed.
_UNIT = "fmu.c"
#: Its parts (SL_UNIT in runtime/fmu.c) that servolab's own build compiles in parallel.
_SPLIT_UNITS = (1, 2)
_RUNTIME_HEADERS = ("model.h", "solver.h")
_FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def inputs_digest(path, model):
    """Hash of everything an FMU is built from, stored as ``resources/build-inputs.txt``.

    The inputs are servolab's and rumoca's versions, the model name, the
    Modelica sources (``.mo`` and ``.order`` files under the library folder,
    by their path relative to it) and servolab's own compiler and runtime
    (by file name).  No absolute path enters, so the digest does not depend on
    where the checkout lives.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.mo`` file or package directory the model is built from.
    model : str
        Qualified model name.

    Returns
    -------
    str
        Hexadecimal SHA-256.
    """
    path = Path(path)
    digest = hashlib.sha256()
    digest.update(f"servolab {__version__}\0rumoca {RUMOCA_VERSION}\0{model}\0".encode())
    root = path if path.is_dir() else path.parent
    for mo in sorted(root.rglob("*")):
        if mo.is_file() and mo.suffix in (".mo", ".order"):
            digest.update(mo.relative_to(root).as_posix().encode() + b"\0" + mo.read_bytes() + b"\0")
    # the modules that turn Modelica into an FMU: a change in them rebuilds every FMU
    package = Path(__file__).parent
    compiler = [*package.glob("*.py"), package.parent / "errors.py", *RUNTIME_DIR.glob("*.[ch]")]
    for src in sorted(compiler, key=lambda p: p.name):
        digest.update(src.name.encode() + b"\0" + src.read_bytes() + b"\0")
    return digest.hexdigest()


def _fmi_headers_dir():
    # found without importing fmpy, which takes a fifth of a second
    spec = importlib.util.find_spec("fmpy")
    if spec is None:
        raise ModuleNotFoundError("No module named 'fmpy'", name="fmpy")
    return Path(spec.origin).with_name("c-code")


def model_identifier(model):
    """The FMI model identifier of a qualified model name.

    Parameters
    ----------
    model : str
        Qualified name, e.g. ``ServoLab.Plants.VoltageDrive``.

    Returns
    -------
    str
        Its last part (``VoltageDrive``), which names the FMU and its library.

    Raises
    ------
    ModelError
        If the last part is not a C identifier.
    """
    short = model.rsplit(".", 1)[-1]
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", short):
        raise ModelError(f"model name '{model}' does not give a valid C identifier")
    return short


def platform_folder():
    """The FMI 2.0 binaries folder of this machine and its shared-library suffix.

    Returns
    -------
    folder : str
        E.g. ``linux64``, ``darwin64``, ``win64``.
    suffix : str
        ``.so``, ``.dylib`` or ``.dll``.

    Raises
    ------
    ToolchainError
        On other systems.
    """
    bits = "64" if sys.maxsize > 2**32 else "32"
    system = platform.system()
    if system == "Linux":
        return "linux" + bits, ".so"
    if system == "Darwin":
        return "darwin" + bits, ".dylib"
    if system == "Windows":
        return "win" + bits, ".dll"
    raise ToolchainError(f"unsupported platform {system}")


def _find_compiler():
    cc = os.environ.get("CC")
    candidates = [cc] if cc else ["cc", "gcc", "clang"]
    for name in candidates:
        found = shutil.which(name)
        if found:
            return found
    raise ToolchainError(
        f"no C compiler found ({'CC=' + cc if cc else 'tried cc, gcc, clang'}); "
        "install one (e.g. apt-get install gcc) or set CC")


def generate_sources(model):
    """The C sources of `model` and its GUID.

    Parameters
    ----------
    model : CompiledModel

    Returns
    -------
    files : dict
        File name -> text: the fixed runtime, the FMI headers, the generated
        ``model.c`` and ``config.h``.
    guid : str
        A hash of all of them (``config.h`` with a placeholder for the GUID
        itself), so that identical sources give identical FMUs and any change
        a new GUID.
    """
    files = {}
    headers_dir = _fmi_headers_dir()
    for name in _RUNTIME_SOURCES + _RUNTIME_HEADERS:
        files[name] = (RUNTIME_DIR / name).read_text()
    for name in _FMI_HEADERS:
        files[name] = (headers_dir / name).read_text()
    files["fmi2Functions.h"] = _with_function_prefix(files["fmi2Functions.h"])
    plan = evaluation_plan(model)
    files["model.c"] = generate_model_c(model, plan)
    # config.h is hashed too, with a placeholder where the GUID goes
    placeholder = "{GUID}"
    files["config.h"] = generate_config_h(model, placeholder, plan)
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    h = digest.hexdigest()
    guid = f"{{{h[0:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}}}"
    # the GUID in place of its placeholder (generating config.h again costs its analyses twice)
    files["config.h"] = files["config.h"].replace(c_string(placeholder), c_string(guid), 1)
    return files, guid


def _with_function_prefix(header):
    """fmpy's fmi2Functions.h with the FMI 2.0 standard's FMI2_FUNCTION_PREFIX (fmpy drops it)."""
    fixed = "#define fmi2FullName(name) name"
    if fixed not in header:
        raise ToolchainError("fmpy's fmi2Functions.h has changed: cannot add FMI2_FUNCTION_PREFIX")
    standard = ("#if defined(FMI2_FUNCTION_PREFIX)\n"
                "  #define fmi2Paste(a,b)     a ## b\n"
                "  #define fmi2PasteB(a,b)    fmi2Paste(a,b)\n"
                "  #define fmi2FullName(name) fmi2PasteB(FMI2_FUNCTION_PREFIX, name)\n"
                "#else\n"
                "  #define fmi2FullName(name) name\n"
                "#endif")
    return header.replace(fixed, standard, 1).replace("This definition has been changed to add no prefix.",
                                                      "As in the FMI 2.0 standard headers (servolab).")


def _compile(sources_dir, output):
    cc = _find_compiler()
    # The two units compile at once, on two cores, and link into one library.  Object files get
    # fixed names and no build-id is written, so the same sources link to a byte-identical
    # library; only the fmi2 API is exported.
    flags = ["-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-I."]
    objects = [f"unit{k}.o" for k in _SPLIT_UNITS]
    _run_compiler(cc, [[cc, *flags, f"-DSL_UNIT={k}", "-c", _UNIT, "-o", obj]
                       for k, obj in zip(_SPLIT_UNITS, objects, strict=True)], sources_dir)
    _run_compiler(cc, [[cc, "-shared", "-Wl,--build-id=none", "-o", str(output), *objects, "-lm"]],
                  sources_dir)


def _run_compiler(cc, commands, cwd):
    """Run the compiler `commands` (argument lists) in `cwd` all at once and wait for them."""
    with contextlib.ExitStack() as stack:
        runs = []
        for cmd in commands:
            err = stack.enter_context(tempfile.TemporaryFile())
            try:
                proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=err)
            except OSError as exc:
                raise ToolchainError(f"cannot run the C compiler {cc}: {exc}") from None
            runs.append((cmd, err, stack.enter_context(proc)))   # on leaving: waited for
        for cmd, err, proc in runs:
            if proc.wait() != 0:
                err.seek(0)
                raise ToolchainError(f"C compiler failed ({' '.join(cmd[:1] + cmd[-3:])}):\n"
                                     f"{err.read().decode(errors='replace').strip()[:4000]}")


def check_out_dir(out_dir):
    """Check before compiling that the FMU can be written to `out_dir`.

    The directory, or else its nearest existing parent (where it will be
    created), must be a directory in which a file can be created.

    Parameters
    ----------
    out_dir : str or pathlib.Path

    Returns
    -------
    pathlib.Path
        `out_dir` (not created yet if it did not exist).

    Raises
    ------
    ConfigurationError
        If `out_dir` or a parent is a file, or the directory is not writable.
    """
    out_dir = Path(out_dir)
    existing = next(p for p in (out_dir, *out_dir.absolute().parents) if p.exists())
    if not existing.is_dir():
        raise ConfigurationError(f"output directory (--out) {out_dir}: {existing} is a file, "
                                 f"not a directory", name="out_dir")
    try:
        tempfile.TemporaryFile(dir=existing, prefix=".servolab-probe-").close()
    except OSError as exc:
        raise ConfigurationError(f"output directory (--out) {out_dir}: cannot write to {existing} "
                                 f"({exc.strerror or exc})", name="out_dir") from None
    return out_dir


def _write_zip(target, entries):
    """Write the FMU zip `target` through a temporary name of this build's own, then rename it."""
    partial = target.with_name(f".{target.name}.{os.getpid()}.{os.urandom(4).hex()}.part")
    try:
        with zipfile.ZipFile(partial, "x", zipfile.ZIP_DEFLATED) as zf:
            for name, data in sorted(entries):
                info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                zf.writestr(info, data)
        os.replace(partial, target)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise


def _compile_model(path, model, identifier):
    # in one deep-stack thread: the pipeline and codegen recurse on expressions too (sympy)
    flat = load_flat_model(path, model)
    compiled = compile_flat_model(flat, identifier)
    files, guid = generate_sources(compiled)
    nominals = {v.name: v.nominal for v in flat.variables if v.nominal is not None}
    return compiled, files, guid, nominals


def library_version(path, model):
    """The ``version`` annotation of the library `model` belongs to (the FMU's ``version``).

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.mo`` file or package directory the model is built from.
    model : str
        Qualified model name; its first part must be the outermost package.

    Returns
    -------
    str or None
        E.g. ``"0.1.0"`` for ``ServoLab.*``; None outside a package or without the annotation.
    """
    path = Path(path)
    folder = path if path.is_dir() else path.parent
    if not (folder / "package.mo").is_file():
        return None
    while (folder.parent / "package.mo").is_file() and folder.parent != folder:
        folder = folder.parent
    text = (folder / "package.mo").read_text(errors="replace")
    top = model.split(".", 1)[0]
    if not re.search(rf"\bpackage\s+{re.escape(top)}\b", text):
        return None
    found = re.search(r"\bversion\s*=\s*\"([^\"]*)\"", text)
    return found.group(1) if found else None


def build_fmu(path, model, out_dir, *, stamp=None):
    """Build the FMU of a Modelica model.

    Parameters
    ----------
    path : str or pathlib.Path
        A ``.mo`` file or a package directory.
    model : str
        Qualified model name, e.g. ``ServoLab.Plants.VoltageDrive``.
    out_dir : str or pathlib.Path
        Where ``<ShortName>.fmu`` is written.
    stamp : str, optional
        Text stored as ``resources/build-inputs.txt`` (used by
        :func:`servolab.compiler.manifest.build_all` to skip unchanged
        rebuilds); default :func:`inputs_digest` of `path` and `model`, as
        the manifest build records it.

    Returns
    -------
    pathlib.Path
        The FMU written.

    Raises
    ------
    ModelError, UnsupportedError, StructureError
        For problems in the model, naming the file:line or variables.
    ToolchainError
        If no C compiler is available or it fails.
    ConfigurationError
        If `out_dir` is a file or not writable (checked before compiling).

    Notes
    -----
    The zip is written under a temporary name of its own in `out_dir`
    (``.<Name>.fmu.<pid>.<random>.part``) and renamed, so concurrent builds
    into one directory do not overwrite each other's partial files.
    """
    identifier = model_identifier(model)
    check_out_dir(out_dir)
    if stamp is None:
        stamp = inputs_digest(path, model)
    compiled, files, guid, nominals = run_deep(_compile_model, path, model, identifier)
    xml = model_description_xml(compiled, guid, [_UNIT],
                                f"servolab {__version__} (rumoca {RUMOCA_VERSION})",
                                version=library_version(path, model), nominals=nominals)
    folder, ext = platform_folder()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="servolab-") as tmp:
        src = Path(tmp) / "sources"
        src.mkdir()
        for name, text in files.items():
            (src / name).write_text(text)
        library = Path(tmp) / (identifier + ext)
        _compile(src, library)
        entries = [("modelDescription.xml", xml.encode())]
        entries += [(f"sources/{n}", files[n].encode()) for n in sorted(files)]
        entries.append((f"binaries/{folder}/{identifier}{ext}", library.read_bytes()))
        entries.append(("resources/build-inputs.txt", stamp.encode()))
        target = out_dir / f"{identifier}.fmu"
        _write_zip(target, entries)
    return target
