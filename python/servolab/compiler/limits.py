"""Limits on the Modelica sources, checked before rumoca reads them.

rumoca 0.10.2 reads every ``.mo`` file of the package folder (not only the
model's file) and fails on one that is not UTF-8 with a bare error; its
parser and passes recurse on the expression tree and crash the process
(segmentation fault) beyond a few thousand levels; servolab's front-end and
sympy recurse too.  :func:`check_sources` therefore reads each file rumoca
will read, checks that it is UTF-8 and scans it lexically (comments and
strings skipped) for expressions nested deeper than the documented limits,
and :func:`run_deep` gives the compilation a stack and a recursion limit
sized for them.

Measured with rumoca 0.10.2 on the default 8 MiB stack (one equation
``der(x) = -e``): ``e`` = 5000 nested parentheses, 3000 nested ``abs(...)``
or a sum of 5000 terms segfault in rumoca, 2000 nested ``abs(...)`` or a sum
of 2000 terms pass; servolab's translation and sympy's differentiation hit
Python's recursion limit from 200 nested levels of ``x + sin(2*(...))``.
"""

import re
import sys
import threading
import traceback
from pathlib import Path

from ..errors import ModelError
from .flatmodel import SourceLocation

__all__ = ["MAX_NESTING", "MAX_DEPTH", "rumoca_sources", "check_sources", "run_deep"]

#: Most nested parentheses, brackets and braces (calls, subscripts, arrays,
#: modifiers) in one expression.
MAX_NESTING = 200

#: Most levels of an expression tree counting each operator of a chain
#: (``a + b + c`` has two) and each parenthesis level: rumoca builds binary
#: chains as deep trees.
MAX_DEPTH = 1000

# the stack and recursion limit the compilation runs with (run_deep): enough for
# MAX_DEPTH levels in rumoca, the translation and sympy (a 200-level
# x + sin(2*(...)) needs ~8000 Python frames in sympy.diff)
_STACK_BYTES = 256 * 2**20
_RECURSION_LIMIT = 50_000

_TOKEN = re.compile(r"""
    (?P<space>[ \t\r\f\v]+) | (?P<newline>\n)
  | (?P<line_comment>//[^\n]*) | (?P<block_comment>/\*.*?(?:\*/|\Z))
  | (?P<string>"(?:\\.|[^"\\])*(?:"|\Z)) | (?P<quoted>'(?:\\.|[^'\\])*(?:'|\Z))
  | (?P<number>(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)
  | (?P<word>[A-Za-z_]\w*)
  | (?P<open>[(\[{]) | (?P<close>[)\]}])
  | (?P<separator>:=|[,;=])
  | (?P<operator>\.?[-+*/^]|<>|<=|>=|==|[<>])
  | (?P<other>.)
""", re.X | re.S)
_WORD_OPERATORS = {"and", "or", "not"}
_WORD_SEPARATORS = {"then", "else", "elseif", "loop", "in"}


def rumoca_sources(path):
    """The ``.mo`` files rumoca reads to compile a model from `path`.

    The file itself and the other ``.mo`` files of its folder; when the folder
    is a package (it has a ``package.mo``), every ``.mo`` file of the
    outermost enclosing package and of its sub-packages (folders with a
    ``package.mo``) — as rumoca 0.10.2 does (folders without a
    ``package.mo`` inside a package are not read).

    Parameters
    ----------
    path : str or pathlib.Path
        A ``.mo`` file or a package directory.

    Returns
    -------
    list of pathlib.Path
        Sorted, without duplicates.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "package.mo"
    folder = path.parent
    files = {path, *folder.glob("*.mo")}
    if (folder / "package.mo").is_file():
        root = folder
        while (root.parent / "package.mo").is_file() and root.parent != root:
            root = root.parent
        files.update(_package_tree(root))
    return sorted(p for p in files if p.is_file())


def _package_tree(root):
    files = list(root.glob("*.mo"))
    for sub in sorted(root.iterdir()):
        if sub.is_dir() and (sub / "package.mo").is_file():
            files += _package_tree(sub)
    return files


def check_sources(path):
    """Check every file rumoca will read for `path` (see :func:`rumoca_sources`).

    Parameters
    ----------
    path : str or pathlib.Path
        A ``.mo`` file or a package directory.

    Raises
    ------
    ModelError
        ``file:line: ...`` for the first file that is not UTF-8 (with the
        byte offset of the first invalid byte) or that holds an expression
        nested deeper than :data:`MAX_NESTING` parentheses or
        :data:`MAX_DEPTH` levels.
    """
    for file in rumoca_sources(path):
        try:
            data = file.read_bytes()
        except OSError as exc:
            raise ModelError(f"cannot read {file}: {exc.strerror or exc}") from None
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = data.count(b"\n", 0, exc.start) + 1
            raise ModelError(
                f"not UTF-8 (byte 0x{data[exc.start]:02x} at offset {exc.start}); rumoca reads "
                f"every .mo file of the folder {file.parent}, so this file breaks the build of "
                f"any model there", SourceLocation(str(file), line)) from None
        _check_nesting(file, text)


class _Level:
    """One open parenthesis level of the scan: depth of its current segment and its deepest."""

    __slots__ = ("ops", "child", "deepest", "line")

    def __init__(self, line):
        self.ops = 0            # operators in the current segment (between separators)
        self.child = 0          # deepest group closed inside the current segment
        self.deepest = 0        # deepest segment of this level so far
        self.line = line        # where the level (or, at the top, the segment) started

    def end_segment(self):
        self.deepest = max(self.deepest, self.ops + self.child)
        self.ops = self.child = 0
        return self.deepest


def _check_nesting(file, text):
    """Raise a ModelError at the first expression of `text` beyond MAX_NESTING or MAX_DEPTH.

    The depth of a group is 1 + its deepest segment, a segment's depth is its
    operators plus its deepest group: an upper bound of the expression tree's
    depth, whatever the operators' precedence and associativity.
    """
    line = 1
    stack = [_Level(1)]
    for m in _TOKEN.finditer(text):
        kind = m.lastgroup
        if kind in ("space", "line_comment", "other", "number", "quoted"):
            continue
        if kind in ("newline", "block_comment", "string"):
            line += m.group().count("\n")
            continue
        top = stack[-1]
        if top.line is None:        # a segment's line is that of its first token
            top.line = line
        if kind == "word":
            word = m.group()
            kind = ("operator" if word in _WORD_OPERATORS
                    else "separator" if word in _WORD_SEPARATORS else "name")
        if kind == "open":
            if len(stack) > MAX_NESTING:
                _too_deep(file, line, f"nested deeper than {MAX_NESTING} levels")
            stack.append(_Level(line))
        elif kind == "close" and len(stack) > 1:
            depth = stack.pop().end_segment() + 1
            stack[-1].child = max(stack[-1].child, depth)
        elif kind == "operator":
            top.ops += 1
        elif kind == "separator":
            _end_top_segment(file, stack)
            stack[-1].line = None
    while len(stack) > 1:       # unbalanced: rumoca reports it, but first bound what is open
        depth = stack.pop().end_segment() + 1
        stack[-1].child = max(stack[-1].child, depth)
    _end_top_segment(file, stack)


def _end_top_segment(file, stack):
    level = stack[-1]
    depth = level.ops + level.child
    if len(stack) == 1 and depth > MAX_DEPTH:       # line is set: depth > 0 needs a token
        _too_deep(file, level.line, f"nested deeper than {MAX_DEPTH} levels (operators and parentheses)")
    level.end_segment()


def _too_deep(file, line, what):
    raise ModelError(f"expression {what}", SourceLocation(str(file), line))


_DEEP = threading.local()
_LIMIT_LOCK = threading.Lock()
_LIMIT_USERS = [0, None]        # compilations running in deep threads, the limit before them


def run_deep(function, *args):
    """Call ``function(*args)`` in a thread with a large stack and a high recursion limit.

    The expression trees the source limits allow (:data:`MAX_DEPTH`) recurse
    deeper than Python's default limit of 1000 frames in the front-end and in
    sympy, and than the 8 MiB main-thread stack in rumoca; a thread of its own
    gets 256 MiB (reserved, not used) and the limit is raised while any such
    call runs.  Called from such a thread, it calls `function` directly.

    Parameters
    ----------
    function : callable
        The compilation step.
    *args
        Its arguments.

    Returns
    -------
    object
        What `function` returned; what it raised is raised here.
    """
    if getattr(_DEEP, "active", False):
        return function(*args)
    from .frontend import import_rumoca

    import_rumoca()    # its import lowers the recursion limit to 3000: import it first

    outcome = {}

    def target():
        _DEEP.active = True
        try:
            outcome["value"] = function(*args)
        except BaseException as exc:     # re-raised in the caller's thread
            _clear_frames(exc)
            outcome["error"] = exc

    with _LIMIT_LOCK:
        if _LIMIT_USERS[0] == 0:
            _LIMIT_USERS[1] = sys.getrecursionlimit()
            sys.setrecursionlimit(max(_LIMIT_USERS[1], _RECURSION_LIMIT))
        _LIMIT_USERS[0] += 1
    try:
        with _LIMIT_LOCK:       # stack_size is process-wide: set it only around this start
            previous = threading.stack_size(_STACK_BYTES)
            try:
                thread = threading.Thread(target=target, name="servolab-compile", daemon=True)
                thread.start()
            finally:
                threading.stack_size(previous)
        thread.join()
    finally:
        with _LIMIT_LOCK:
            _LIMIT_USERS[0] -= 1
            if _LIMIT_USERS[0] == 0:
                sys.setrecursionlimit(_LIMIT_USERS[1])
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]


def _clear_frames(exc, seen=None):
    # rumoca's objects must be freed in the thread that made them ("unsendable"):
    # drop the locals of the frames an exception keeps, in its whole chain
    seen = set() if seen is None else seen
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        traceback.clear_frames(exc.__traceback__)
        if exc.__cause__ is not None:
            _clear_frames(exc.__cause__, seen)
        exc = exc.__context__
