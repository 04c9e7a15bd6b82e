"""Front-end adapter: Modelica source -> :class:`~servolab.flatmodel.FlatModel`.

This is the only module that knows rumoca.  rumoca parses, resolves and
flattens the model; its flat DAE (``Model.to_dict("dae")``: variables, an
expression node graph and residual equations) is translated here into
scalar sympy equations.  Array expressions are evaluated with Modelica's
array semantics and scalarized.
"""

import re
import sys
from pathlib import Path

import numpy as np
import sympy

from ..errors import ModelError, UnsupportedError
from .flatmodel import (
    TIME,
    Assertion,
    Equation,
    FlatModel,
    Relation,
    SourceLocation,
    Variable,
    WhenAssignment,
)
from .limits import check_sources, run_deep

__all__ = ["load_flat_model", "library_path", "import_rumoca", "RUMOCA_VERSION"]

#: The rumoca release the adapter was written against (pinned in pyproject.toml).
RUMOCA_VERSION = "0.10.2"

def import_rumoca():
    """``import rumoca``, without importing IPython where no IPython shell runs.

    rumoca's import registers a notebook cell magic: it imports IPython to ask
    for the running shell, which takes a second or two when IPython is
    installed.  A shell runs only where IPython is imported already, so until
    then IPython is hidden while rumoca is imported (its import error is what
    rumoca expects without IPython); in a shell nothing changes.

    Returns
    -------
    module
        The rumoca module.
    """
    if "rumoca" not in sys.modules and "IPython" not in sys.modules:
        sys.modules["IPython"] = None       # makes "from IPython import ..." raise ImportError
        try:
            import rumoca
        finally:
            del sys.modules["IPython"]
    import rumoca

    return rumoca


_RELATION_OPS = {"greater": ">", "greater_equal": ">=", "less": "<", "less_equal": "<="}
_SYMPY_RELATIONS = {">": sympy.Gt, ">=": sympy.Ge, "<": sympy.Lt, "<=": sympy.Le}

_ELEMENTARY = {
    "sin": sympy.sin, "cos": sympy.cos, "tan": sympy.tan,
    "asin": sympy.asin, "acos": sympy.acos, "atan": sympy.atan,
    "sinh": sympy.sinh, "cosh": sympy.cosh, "tanh": sympy.tanh,
    "exp": sympy.exp, "log": sympy.log, "sqrt": sympy.sqrt,
    "abs": sympy.Abs, "sign": sympy.sign,
    "log10": lambda x: sympy.log(x, 10),
}


def _scalar_names(name, dims):
    if not dims:
        return [name]
    return [f"{name}[{','.join(str(i + 1) for i in idx)}]" for idx in np.ndindex(*dims)]


def library_path(path):
    """`path` relative to its library root: the first parent folder without a ``package.mo``.

    Parameters
    ----------
    path : str or pathlib.Path
        A Modelica source file.

    Returns
    -------
    str
        With ``/`` separators, e.g. ``ServoLab/Machines/DCMotor.mo`` for
        ``<anywhere>/modelica/ServoLab/Machines/DCMotor.mo``, or just the file
        name for a file that is not part of a package.
    """
    path = Path(path).resolve()
    root = path.parent
    while (root / "package.mo").is_file() and root.parent != root:
        root = root.parent
    return path.relative_to(root).as_posix()


class _Sources:
    """Maps rumoca source spans to file:line."""

    def __init__(self, source_map):
        self._files = {}
        for source_id, path, text in source_map.get("files", []):
            starts = [0] + [m.end() for m in re.finditer("\n", text)]
            self._files[source_id] = (path, text, starts, library_path(path))

    def location(self, provenance):
        span = (provenance or {}).get("span") if isinstance(provenance, dict) else None
        if not span or span.get("source") not in self._files:
            return None
        path, _, starts, relative = self._files[span["source"]]
        line = int(np.searchsorted(starts, span["start"], side="right"))
        return SourceLocation(path, line, relative)

    def texts(self):
        return [(path, text) for path, text, _, _ in self._files.values()]


class _Translator:
    """Evaluates rumoca expression nodes to sympy expressions / object arrays."""

    def __init__(self, storage, sources, flat):
        self.sources = sources
        self.flat = flat
        self.nodes = storage["expressions"]["nodes"]
        self.provenance = storage["expressions"].get("provenance", [])
        operands = storage["expressions"]["operands"]
        subscripts = storage["expressions"]["subscripts"]
        # Nodes with a variable number of operands take them in node order
        # from one shared list (and the same for subscripts).
        self.operands = {}
        self.subscripts = {}
        op_pos = sub_pos = 0
        for i, node in enumerate(self.nodes):
            (kind, body), = node.items() if isinstance(node, dict) else ((node, None),)
            if isinstance(body, dict) and "operand_count" in body:
                n = body["operand_count"]
                self.operands[i] = operands[op_pos:op_pos + n]
                op_pos += n
            if isinstance(body, dict) and "subscript_count" in body:
                n = body["subscript_count"]
                self.subscripts[i] = subscripts[sub_pos:sub_pos + n]
                sub_pos += n
        self.value_of_var = {}      # rumoca variable index -> sympy symbol or object array
        self.der_of_var = {}        # rumoca variable index -> der symbols (array)
        self.binders = {}
        self.relation_symbols = {}  # (op, lhs, rhs) -> Relation

    def where(self, node_id):
        if node_id < len(self.provenance):
            return self.sources.location(self.provenance[node_id])
        return None

    def fail(self, message, node_id):
        raise UnsupportedError(message, self.where(node_id))

    # -- evaluation --------------------------------------------------------
    def value(self, node_id, no_event=False):
        node = self.nodes[node_id]
        if node == "time" or node == {"coordinate": "time"}:
            return TIME
        (kind, body), = node.items()
        handler = getattr(self, "_" + kind, None)
        if handler is None:
            self.fail(f"unsupported expression kind '{kind}'", node_id)
        return handler(node_id, body, no_event)

    def _literal(self, node_id, body, no_event):
        (kind, v), = body.items()
        if kind == "boolean":
            return sympy.true if v else sympy.false
        if kind == "integer":
            return sympy.Integer(v)
        if kind == "real":
            if float(v).is_integer() and abs(v) < 1e15:
                return sympy.Integer(int(v))
            return sympy.Float(repr(float(v)))
        self.fail(f"unsupported literal of type {kind}", node_id)

    def _coordinate(self, node_id, body, no_event):
        if body == "time":
            return TIME
        (kind, ref), = body.items()
        if kind == "binder":
            return sympy.Integer(self.binders[(ref["domain"], ref["ordinal"])])
        if kind == "derivative":
            if ref not in self.der_of_var:
                self.fail("der() of a variable that is not continuous", node_id)
            return self.der_of_var[ref]
        if ref not in self.value_of_var:
            self.fail(f"reference to unsupported variable #{ref}", node_id)
        if kind.startswith("pre_"):
            return _elementwise(self.pre_symbol, self.value_of_var[ref])
        return self.value_of_var[ref]

    def pre_symbol(self, sym):
        pre = sympy.Symbol(f"pre({sym.name})", real=True)
        self.flat.pre_of[pre] = sym
        return pre

    def _index(self, node_id, body, no_event):
        base = self.value(body["base"], no_event)
        idx = []
        for sub in self.subscripts[node_id]:
            (kind, arg), = sub["kind"].items() if isinstance(sub["kind"], dict) else ((sub["kind"], None),)
            if kind == "index":
                i = self.value(arg, no_event)
                if not (isinstance(i, sympy.Integer) or (isinstance(i, np.ndarray))):
                    i = sympy.sympify(i)
                    if not i.is_Integer:
                        self.fail("array subscript must be a constant integer", node_id)
                if isinstance(i, np.ndarray):
                    idx.append([int(k) - 1 for k in i.ravel()])
                else:
                    idx.append(int(i) - 1)
            elif kind in ("colon", "all"):
                idx.append(slice(None))
            else:
                self.fail(f"unsupported subscript '{kind}'", node_id)
        if not isinstance(base, np.ndarray):
            self.fail("subscript on a scalar", node_id)
        try:
            return base[tuple(idx)]
        except IndexError:
            raise ModelError("array index out of bounds", self.where(node_id)) from None

    def _array(self, node_id, body, no_event):
        items = [self.value(o, no_event) for o in self.operands[node_id]]
        return _stack(items)

    def _unary(self, node_id, body, no_event):
        v = self.value(body["operand"], no_event)
        op = body["operator"]
        if op in ("negate", "minus", "elementwise_negate"):
            return -v if not isinstance(v, np.ndarray) else np.negative(v)
        if op in ("plus", "elementwise_plus"):
            return v
        if op == "not":
            return _elementwise(lambda x: sympy.Not(_as_bool(x)), v)
        self.fail(f"unsupported unary operator '{op}'", node_id)

    def _binary(self, node_id, body, no_event):
        op = body["operator"]
        a = self.value(body["lhs"], no_event)
        b = self.value(body["rhs"], no_event)
        if op in _RELATION_OPS:
            return self.relation(_RELATION_OPS[op], a, b, node_id, no_event)
        if op in ("equal", "not_equal"):
            if _depends_on_continuous(a, b, self.flat, real_only=True):
                self.fail("'==' / '<>' on Real variables is not allowed", node_id)
            rel = sympy.Eq(a, b) if op == "equal" else sympy.Ne(a, b)
            return rel
        if op in ("add", "elementwise_add"):
            return _arith(np.add, a, b)
        if op in ("subtract", "elementwise_subtract"):
            return _arith(np.subtract, a, b)
        if op == "multiply":
            return _multiply(a, b)
        if op == "elementwise_multiply":
            return _arith(np.multiply, a, b)
        if op in ("divide", "elementwise_divide"):
            return _arith(lambda x, y: x / y, a, b)
        if op in ("power", "elementwise_power"):
            if isinstance(a, np.ndarray) and op == "power":
                self.fail("matrix power is not supported", node_id)
            return _arith(lambda x, y: x ** y, a, b)
        if op == "and":
            return _arith(lambda x, y: sympy.And(_as_bool(x), _as_bool(y)), a, b)
        if op == "or":
            return _arith(lambda x, y: sympy.Or(_as_bool(x), _as_bool(y)), a, b)
        self.fail(f"unsupported operator '{op}'", node_id)

    def _conditional(self, node_id, body, no_event):
        ops = self.operands[node_id]
        # c1, v1, c2, v2, ..., else
        conds = [self.value(o, no_event) for o in ops[0:-1:2]]
        vals = [self.value(o, no_event) for o in ops[1:-1:2]] + [self.value(ops[-1], no_event)]
        for c in conds:
            if isinstance(c, np.ndarray):
                self.fail("array-valued if-condition", node_id)
        shape = next((v.shape for v in vals if isinstance(v, np.ndarray)), None)
        if shape is None:
            return _piecewise(conds, vals)
        out = np.empty(shape, dtype=object)
        for idx in np.ndindex(*shape):
            out[idx] = _piecewise(conds, [v[idx] if isinstance(v, np.ndarray) else v for v in vals])
        return out

    def _builtin(self, node_id, body, no_event):
        name = body["builtin"]
        ops = self.operands.get(node_id, [])
        if name == "no_event":
            return self.value(ops[0], True)
        args = [self.value(o, no_event) for o in ops]
        if name in _ELEMENTARY:
            return _elementwise(_ELEMENTARY[name], args[0])
        if name == "smooth":
            return args[1]
        if name in ("min", "max"):
            f = sympy.Min if name == "min" else sympy.Max
            if len(args) == 1:
                return f(*np.asarray(args[0]).ravel())
            return _arith(f, args[0], args[1])
        if name == "atan2":
            return _arith(sympy.atan2, args[0], args[1])
        if name == "sum":
            return sympy.Add(*np.asarray(args[0]).ravel())
        if name == "product":
            return sympy.Mul(*np.asarray(args[0]).ravel())
        if name == "transpose":
            return np.asarray(args[0]).T
        if name in ("promoted_cat1", "cat1", "promoted_cat2", "cat2"):
            arrays = [_as_matrix(a) for a in args]
            return np.concatenate(arrays, axis=0 if name.endswith("1") else 1)
        if name in ("zeros", "ones"):
            dims = [int(a) for a in args]
            return np.full(dims, sympy.Integer(0 if name == "zeros" else 1), dtype=object)
        if name == "fill":
            return np.full([int(a) for a in args[1:]], args[0], dtype=object)
        if name == "identity":
            n = int(args[0])
            return np.array(sympy.eye(n).tolist(), dtype=object)
        if name == "cross":
            x, y = args
            return np.array([x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2],
                             x[0] * y[1] - x[1] * y[0]], dtype=object)
        if name == "der":
            return _elementwise(self.flat_time_derivative, args[0])
        self.fail(f"built-in function '{name}' is not supported", node_id)

    def _function_call(self, node_id, body, no_event):
        self.fail("calls of user-defined functions are not supported", node_id)

    # -- relations -----------------------------------------------------------
    def relation(self, op, a, b, node_id, no_event):
        if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
            self.fail("relation between arrays", node_id)
        if no_event or not _depends_on_continuous(a, b, self.flat):
            return _SYMPY_RELATIONS[op](a, b)
        key = (op, a, b)
        if key not in self.relation_symbols:
            k = len(self.relation_symbols)
            sym = sympy.Symbol(f"__rel{k}")
            self.relation_symbols[key] = Relation(op, a, b, sym, self.where(node_id))
        return self.relation_symbols[key].symbol

    def flat_time_derivative(self, expr):
        der_sym = {x: d for d, x in self.flat.derivative_of.items()}
        out = sympy.diff(expr, TIME)
        for s in sorted(expr.free_symbols, key=lambda s: s.name):
            if s in der_sym:
                out += sympy.diff(expr, s) * der_sym[s]
            elif s != TIME and sympy.diff(expr, s) != 0 and not _is_known_constant(s, self.flat):
                raise UnsupportedError(f"der() of an expression in '{s}' which is not a state")
        return out


class _WhenTriggers:
    """Decodes rumoca's when activations into lists of trigger conditions."""

    def __init__(self, storage, tr):
        self.conditions = storage.get("conditions", [])
        self.relations = storage.get("relations", [])
        self.tr = tr

    def of(self, activation, loc):
        if not isinstance(activation, dict) or "when" not in activation:
            raise UnsupportedError(f"unsupported activation {activation!r}", loc)
        return self._expand(activation["when"]["trigger"], loc)

    def condition(self, index, loc):
        """A condition that is evaluated, not watched for events (assertions)."""
        node = self.conditions[index]["node"]
        (kind, body), = node.items() if isinstance(node, dict) else ((node, None),)
        if kind == "discrete":
            return _as_bool(self.tr.value(body, True))
        if kind == "not":
            return sympy.Not(self.condition(body, loc))
        if kind in ("and", "or"):
            combine = sympy.And if kind == "and" else sympy.Or
            return combine(self.condition(body["lhs"], loc), self.condition(body["rhs"], loc))
        raise UnsupportedError(f"assert condition of kind '{kind}' is not supported", loc)

    def _expand(self, index, loc):
        node = self.conditions[index]["node"]
        if node == "initial":
            return ["initial"]
        (kind, body), = node.items()
        if kind == "any_rise":
            return self._expand(body["lhs"], loc) + self._expand(body["rhs"], loc)
        if kind == "relation":
            return [_as_bool(self.tr.value(self.relations[body]["relation"]["expression"]))]
        raise UnsupportedError(f"when-condition of kind '{kind}' is not supported", loc)


def _is_known_constant(sym, flat):
    for v in flat.variables:
        if v.symbol == sym:
            return v.kind in ("parameter", "constant")
    return False


def _depends_on_continuous(a, b, flat, real_only=False):
    """True when a relation may change during continuous integration (or, with
    `real_only`, involves a Real variable that is not a parameter)."""
    syms = set()
    for e in (a, b):
        syms |= getattr(e, "free_symbols", set())
    if TIME in syms:
        return True
    by_symbol = {v.symbol: v for v in flat.variables}
    for s in syms:
        v = by_symbol.get(s)
        if s in flat.derivative_of:
            return True
        if v is not None and v.kind in ("continuous", "input") and (not real_only or v.type == "Real"):
            return True
    return False


def _is_condition(x):
    """True for boolean-valued expressions (sympy's Symbol is a Boolean too, so test the kinds)."""
    return (isinstance(x, (sympy.core.relational.Relational, sympy.logic.boolalg.BooleanFunction,
                           sympy.logic.boolalg.BooleanAtom))
            or isinstance(x, sympy.Symbol) and x.name.startswith("__rel"))


def _as_bool(x):
    if _is_condition(x):
        return x
    # a Boolean variable stored as 0/1: its value only changes at events
    return sympy.Gt(x, sympy.Rational(1, 2))


def _piecewise(conds, vals):
    pieces = [(v, _as_bool(c)) for c, v in zip(conds, vals[:-1], strict=False)]
    pieces.append((vals[-1], True))
    if any(_is_condition(v) for v in vals):
        pieces = [(_bool_value(v), c) for v, c in pieces]
    return sympy.Piecewise(*pieces)


def _bool_value(v):
    if v is sympy.true:
        return sympy.Integer(1)
    if v is sympy.false:
        return sympy.Integer(0)
    if _is_condition(v):
        return sympy.Piecewise((1, v), (0, True))
    return v


def _stack(items):
    if any(isinstance(i, np.ndarray) for i in items):
        return np.stack([np.asarray(i, dtype=object) for i in items])
    out = np.empty(len(items), dtype=object)
    out[:] = items
    return out


def _as_matrix(a):
    a = np.asarray(a, dtype=object)
    while a.ndim < 2:
        a = a.reshape((1,) * (2 - a.ndim) + a.shape)
    return a


def _elementwise(f, v):
    if isinstance(v, np.ndarray):
        out = np.empty(v.shape, dtype=object)
        for idx in np.ndindex(*v.shape):
            out[idx] = f(v[idx])
        return out
    return f(v)


def _arith(f, a, b):
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a2, b2 = np.broadcast_arrays(np.asarray(a, dtype=object), np.asarray(b, dtype=object))
        out = np.empty(a2.shape, dtype=object)
        for idx in np.ndindex(*a2.shape):
            out[idx] = f(a2[idx], b2[idx])
        return out
    return f(a, b)


def _multiply(a, b):
    if isinstance(a, np.ndarray) and isinstance(b, np.ndarray):
        if a.ndim == 1 and b.ndim == 1:
            return sympy.Add(*[x * y for x, y in zip(a, b, strict=False)])
        out = np.dot(a, b)
        return out
    return _arith(lambda x, y: x * y, a, b)


def _literal_number(expr):
    """The Python number of a constant expression, else None."""
    try:
        v = sympy.sympify(expr)
    except (TypeError, sympy.SympifyError):
        return None
    if v is sympy.true:
        return 1.0
    if v is sympy.false:
        return 0.0
    if v.is_number:
        return float(v)
    return None


def _experiment_annotation(texts, model_name):
    short = model_name.rsplit(".", 1)[-1]
    pattern = re.compile(r"\b(model|block|class)\s+" + re.escape(short) + r"\b")
    for _, text in texts:
        m = pattern.search(text)
        if not m:
            continue
        end = re.search(r"\bend\s+" + re.escape(short) + r"\s*;", text[m.end():])
        body = text[m.end(): m.end() + end.start()] if end else text[m.end():]
        out = {}
        solver = re.search(r"__servolab\s*\(\s*solver\s*=\s*\"(\w+)\"", body)
        if solver:
            out["solver"] = solver.group(1)
        e = re.search(r"experiment\s*\(([^)]*)\)", body)
        if not e:
            return out
        for key, val in re.findall(r"(\w+)\s*=\s*([-+0-9.eE]+)", e.group(1)):
            out[key] = float(val)
        return out
    return {}


def _class_description(texts, model_name):
    """The description string of the class `model_name` (rumoca's DAE does not carry it)."""
    short = model_name.rsplit(".", 1)[-1]
    pattern = re.compile(r"\b(?:model|block|class)\s+" + re.escape(short) + r'\s*"((?:\\.|[^"\\])*)"')
    for _, text in texts:
        m = pattern.search(text)
        if m:
            return m.group(1).replace('\\"', '"')
    return ""


def _parse_rumoca_message(text):
    """(message, SourceLocation or None) from a rumoca error or diagnostic text."""
    m = re.search(r"([^\s\[\]]+\.mo):(\d+)(?::\d+)?", text)
    loc = SourceLocation(m.group(1), int(m.group(2))) if m else None
    lines = [ln.strip() for ln in text.strip().splitlines() if ln.strip()]
    marked = [ln.lstrip("×").strip() for ln in lines if ln.startswith("×")]
    first = marked[0] if marked else (lines[0] if lines else text)
    first = re.sub(r"^\S+ could not be compiled: ", "", first)
    first = re.sub(r"^todae failed: \S+ failed in ToDae: ", "", first)
    return first, loc


def _line_of(path, pattern):
    """SourceLocation of the first line of `path` matching the regex `pattern`, else None."""
    try:
        for number, line in enumerate(Path(path).read_text(errors="replace").splitlines(), 1):
            if re.search(pattern, line):
                return SourceLocation(str(path), number, library_path(path))
    except OSError:
        pass
    return None


def _candidate_files(path):
    folder = Path(path).parent
    return [Path(path)] + sorted(p for p in folder.rglob("*.mo") if p != Path(path))


_CLASS_RE = re.compile(
    r"^\s*(?:(?:partial|encapsulated|final|replaceable|redeclare|expandable|pure|impure|operator)\s+)*"
    r"(model|block|class|package|connector|record|function|type)\s+(\w+)\b(\s*=)?")
_END_RE = re.compile(r"^\s*end\s+(\w+)\s*;")


def declared_classes(files):
    """Qualified name -> kind (``model``, ``package``, ...) of the classes declared in `files`.

    A line-based scan (comments and strings are not parsed), used only to
    explain why rumoca could not find a model; unreadable files are skipped.

    Parameters
    ----------
    files : iterable of pathlib.Path
        Modelica sources; a ``within`` clause prefixes their classes.

    Returns
    -------
    dict
        E.g. ``{"P": "package", "P.A": "model"}``.
    """
    classes = {}
    for file in files:
        try:
            text = Path(file).read_text(errors="replace")
        except OSError:
            continue
        within = re.search(r"^\s*within\s+([\w.]+)\s*;", text, re.M)
        stack = [within.group(1)] if within else []
        for line in text.splitlines():
            m = _CLASS_RE.match(line)
            if m:
                classes.setdefault(".".join([*stack, m.group(2)]), m.group(1))
                if not m.group(3):      # not a short class definition (A = B)
                    stack.append(m.group(2))
            elif (end := _END_RE.match(line)) and stack and stack[-1] == end.group(1):
                stack.pop()
    return classes


def _not_found(path, model, raw):
    """A ModelError for a `model` that `path` does not declare as a model, else None."""
    if "resolve/parse failed" not in raw:
        return None
    classes = declared_classes(_candidate_files(path))
    kind = classes.get(model)
    if kind == "package":
        return ModelError(f"{model} is a package, not a model", str(path))
    if kind is None:
        if path.name != "package.mo":   # a single file: its own models
            classes = declared_classes([path])
        models = [n for n, k in classes.items() if k in ("model", "block", "class")]
        parent = model.rpartition(".")[0]
        models = [n for n in models if n.startswith(parent + ".")] or models
        shown = ", ".join(models[:12]) + (", …" if len(models) > 12 else "")
        return ModelError(f"{model} not found in {path} (models there: {shown or 'none'})")
    return None


def _compile(path, model):
    rumoca = import_rumoca()
    session = rumoca.Session()
    try:
        return session.load(str(path), model=model)
    except rumoca.RumocaError as exc:
        raw = str(exc)
    if (error := _not_found(path, model, raw)) is not None:
        raise error
    message, location = _parse_rumoca_message(raw)
    if location is None:
        try:
            for diag in rumoca.validate(str(path), model=model) or []:
                msg, loc = _parse_rumoca_message(str(diag.message))
                if loc is not None:
                    message, location = msg, loc
                    break
        except rumoca.RumocaError:  # validate only serves to find a line number
            pass
    if location is None:
        # rumoca names the class but not the line: find where it is used
        quoted = re.search(r"'([^']+)'", message)
        short = model.rsplit(".", 1)[-1]
        pattern = (r"\b" + re.escape(quoted.group(1)) + r"\b" if quoted
                   else r"\b(model|block|class)\s+" + re.escape(short) + r"\b")
        for candidate in _candidate_files(path):
            location = _line_of(candidate, pattern)
            if location:
                break
    raise ModelError(message, location or str(path))


def load_flat_model(path, model):
    """Compile the Modelica model `model` from `path` to a :class:`FlatModel`.

    Every ``.mo`` file rumoca will read is checked first
    (:func:`servolab.compiler.limits.check_sources`: UTF-8, expression
    nesting), then rumoca and the translation run in a thread with a stack
    and recursion limit sized for the nesting allowed
    (:func:`servolab.compiler.limits.run_deep`).

    Parameters
    ----------
    path : str or pathlib.Path
        A ``.mo`` file, or a package directory / ``package.mo``; rumoca also
        reads the other ``.mo`` files in the same folder.
    model : str
        Fully qualified name of the model, e.g. ``ServoLab.Plants.VoltageDrive``.

    Returns
    -------
    FlatModel

    Raises
    ------
    ModelError
        For syntax errors, unknown classes and unbalanced models, with
        ``file:line`` where rumoca gives one; for a source file that is not
        UTF-8 or nests expressions beyond the limits, before rumoca reads it.
    UnsupportedError
        For constructs outside the supported subset.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "package.mo"
    if not path.exists():
        raise ModelError(f"no such file: {path}")
    check_sources(path)
    return run_deep(_load_flat_model, path, model)


def _load_flat_model(path, model):
    """load_flat_model after the checks.

    Long because it is one pass over rumoca's DAE (variables, their attributes,
    equations, when-clauses, asserts) whose parts share the translator's state.
    """
    data = _compile(path, model).to_dict("dae")     # rumoca's Model is freed here, in this thread
    storage = data["storage"]
    sources = _Sources(data.get("source_map", {}))
    flat = FlatModel(name=model)
    flat.experiment = _experiment_annotation(sources.texts(), model)
    flat.description = _class_description(sources.texts(), model)
    flat.source_files = sorted({p for p, _ in sources.texts()})
    tr = _Translator(storage, sources, flat)
    value_types = storage["value_types"]

    actions = storage.get("event_actions", [])
    unsupported = [k for k in ("functions", "initialization_equation_operations",
                               "clocks", "previous_values", "delays", "model_event_transactions")
                   if storage.get(k)]
    if any(next(iter(a["kind"])) not in ("assert", "warning") for a in actions):
        unsupported.insert(0, "event_actions")
    if unsupported:
        what = {"functions": "user-defined functions",
                "initialization_equation_operations": "initial equations",
                "event_actions": "reinit() and other event actions",
                "clocks": "sample() and synchronous clocks (write 'when time >= t_next then' instead)",
                "previous_values": "pre()", "delays": "delay()",
                "model_event_transactions": "when-equations"}
        where = sources.location(_first_provenance(storage[unsupported[0]]))
        raise UnsupportedError(f"{what[unsupported[0]]} are not supported (model {model})", where)

    # Declare symbols first: expressions refer to variables by index.
    rumoca_vars = storage["variables"]
    declared = []
    for index, rv in enumerate(rumoca_vars):
        attrs = rv["attributes"]
        vtype = value_types[rv["value_type"]]
        if vtype.get("record_name"):
            raise UnsupportedError(f"record variable '{rv['name']}' is not supported",
                                   sources.location(rv.get("declaration")))
        scalar = {"real": "Real", "integer": "Integer", "boolean": "Boolean"}.get(vtype["scalar"])
        if scalar is None:
            raise UnsupportedError(f"variable '{rv['name']}' of type {vtype['scalar']} is not supported",
                                   sources.location(rv.get("declaration")))
        dims = vtype["dimensions"]
        names = _scalar_names(rv["name"], dims)
        syms = [sympy.Symbol(n, real=True) for n in names]
        tr.value_of_var[index] = syms[0] if not dims else np.array(syms, dtype=object).reshape(dims)
        role = rv["role"]
        kind = {"parameter": "parameter", "constant": "constant", "input": "input",
                "state": "continuous", "algebraic": "continuous", "output": "continuous",
                "discrete_value": "discrete", "discrete_real": "discrete"}.get(role)
        if kind is None:
            raise UnsupportedError(f"variable '{rv['name']}' with role {role} is not supported",
                                   sources.location(rv.get("declaration")))
        if rv.get("variability") == "constant":
            kind = "constant"
        causality = attrs.get("causality") or "local"
        if causality not in ("parameter", "input", "output", "local"):
            causality = "local"
        if kind in ("parameter", "constant"):
            causality = "parameter"
        loc = sources.location(rv.get("declaration"))
        for n, s in zip(names, syms, strict=True):
            v = Variable(name=n, kind=kind, type=scalar, causality=causality, symbol=s,
                         unit=attrs.get("unit"), description=attrs.get("description") or "",
                         state_select=str(attrs.get("state_select") or "Default").lower(), location=loc)
            flat.variables.append(v)
        declared.append((index, rv, names, dims))
        if kind == "continuous":
            ders = [sympy.Symbol(f"der({n})", real=True) for n in names]
            tr.der_of_var[index] = ders[0] if not dims else np.array(ders, dtype=object).reshape(dims)
            for d, s in zip(ders, syms, strict=True):
                flat.derivative_of[d] = s

    by_name = {v.name: v for v in flat.variables}
    for _index, rv, names, dims in declared:
        attrs = rv["attributes"]

        def per_scalar(node_id, names=names, dims=dims, rv=rv):
            if node_id is None:
                return [None] * len(names)
            val = tr.value(node_id)
            if isinstance(val, np.ndarray):
                flat_vals = list(np.broadcast_to(val, dims).ravel()) if dims else None
                if flat_vals is None:
                    raise ModelError(f"array value for scalar '{rv['name']}'",
                                     sources.location(rv.get("declaration")))
                return flat_vals
            return [val] * len(names)

        bindings = per_scalar(attrs.get("binding"))
        starts = per_scalar(attrs.get("start"))
        fixed = attrs.get("fixed")
        if isinstance(fixed, list):
            fixed = ((fixed * len(names))[: len(names)] if len(fixed) in (1, len(names))
                     else [None] * len(names))
        else:
            fixed = [fixed] * len(names)
        for n, b, s, f in zip(names, bindings, starts, fixed, strict=True):
            v = by_name[n]
            if v.type == "Boolean":
                b = _bool_value(b) if b is not None else None
                s = _bool_value(s) if s is not None else None
            v.binding = b
            v.start = s
            v.fixed = f
            for key in ("min", "max", "nominal"):
                raw = attrs.get(key)
                if raw is not None:
                    number = _literal_number(tr.value(raw)) if isinstance(raw, int) else None
                    setattr(v, key, number)

    triggers = _WhenTriggers(storage, tr)
    for action in actions:
        (kind, body), = action["kind"].items()
        loc = sources.location(action.get("provenance"))
        message = tr.nodes[body["message"]].get("literal", {}).get("string", "assertion failed")
        if kind == "assert":
            failing = triggers.condition(action["guard"], loc)
            condition = failing.args[0] if isinstance(failing, sympy.Not) else sympy.Not(failing)
            flat.assertions.append(Assertion(condition, message, "error", loc))
        else:
            flat.assertions.append(Assertion(_as_bool(tr.value(body["condition"], True)), message, "warning",
                                             loc))
    # Integer / Boolean variables: defined always (b = x > y) or in when-clauses
    for owner in storage.get("discrete_value_owners", []):
        targets = owner["targets"]
        for branch in owner["branches"]:
            loc = sources.location(branch.get("provenance"))
            if len(targets) != 1 or len(branch["values"]) != 1:
                raise UnsupportedError("multi-target discrete equations are not supported", loc)
            target = tr.value_of_var[targets[0]]
            if isinstance(target, np.ndarray):
                raise UnsupportedError("array-valued discrete equation", loc)
            value = _bool_value(tr.value(branch["values"][0]["value"]))
            if branch.get("activation") == "always":
                flat.equations.append(Equation(target - value, loc))
            else:
                flat.when_assignments.append(
                    WhenAssignment(target, value, triggers.of(branch["activation"], loc), loc))
    # discrete Real variables assigned in when-clauses: residual target - expr
    for eq in storage.get("discrete_real_equations", []):
        loc = sources.location(eq.get("provenance"))
        node = tr.nodes[eq["residual"]]
        body = node.get("binary") if isinstance(node, dict) else None
        target = tr.value(body["lhs"]) if body and body["operator"] == "subtract" else None
        if not isinstance(target, sympy.Symbol) or target not in {v.symbol for v in flat.variables}:
            raise UnsupportedError("a when-equation must have the form 'variable = expression'", loc)
        flat.when_assignments.append(
            WhenAssignment(target, tr.value(body["rhs"]), triggers.of(eq["activation"], loc), loc))
    for w in flat.when_assignments:
        var = next(v for v in flat.variables if v.symbol == w.target)
        if var.kind != "discrete":
            raise UnsupportedError(f"'{var.name}' is assigned in a when-equation but is not discrete",
                                   w.location)

    for op in storage["continuous_equation_operations"]:
        (kind, body), = op.items()
        loc = sources.location(body.get("provenance"))
        if kind == "residual":
            _add_residual(flat, tr.value(body["residual"]), loc)
        elif kind == "structured":
            domain = storage["domains"][body["domain"]]
            if domain.get("parent") is not None:
                raise UnsupportedError("nested for-equations are not supported", loc)
            binders = domain["domain"]["binders"]
            ranges = [range(b["lower"], b["upper"] + 1, b["step"]) for b in binders]
            for values in (np.array(np.meshgrid(*ranges, indexing="ij")).reshape(len(ranges), -1).T
                           if body.get("scalar_view") == "BinderSubstitution" else [None]):
                if values is not None:
                    for ordinal, val in enumerate(values):
                        tr.binders[(body["domain"], ordinal)] = int(val)
                for b in body["bodies"]:
                    _add_residual(flat, tr.value(b), loc)
        else:
            raise UnsupportedError(f"equation kind '{kind}' is not supported", loc)

    flat.relations = list(tr.relation_symbols.values())
    _check_constraining_modifiers(sources.texts(), flat)
    return flat


_REPLACEABLE = re.compile(r"\breplaceable\s+([\w.]+)\s+(\w+)\s*")
_CONSTRAINEDBY = re.compile(r"\s*constrainedby\s+[\w.]+\s*(?=\()")
_FINAL_MODIFIER = re.compile(r"^\s*(?:each\s+)?final\s+(\w+)\s*=\s*(\w+)\s*$", re.S)


def _parenthesized(text, start):
    """The parts, split at its top-level commas, of the parenthesized text opening at
    text[start] == '(', and the index after its ')'."""
    parts, depth, last = [], 0, start + 1
    for k in range(start, len(text)):
        ch = text[k]
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if depth == 0:
            return parts + [text[last:k]], k + 1
        if ch == "," and depth == 1:
            parts.append(text[last:k])
            last = k + 1
    return parts + [text[last:]], len(text)


def _constraining_modifiers(text):
    """(component, type, parameter, value, offset) of each ``final parameter = name`` in the
    constraining clause of a replaceable component declared in `text`."""
    for match in _REPLACEABLE.finditer(text):
        end = match.end()
        if text.startswith("(", end):
            end = _parenthesized(text, end)[1]
        clause = _CONSTRAINEDBY.match(text, end)
        if clause is None:
            continue
        for part in _parenthesized(text, clause.end())[0]:
            modifier = _FINAL_MODIFIER.match(part)
            if modifier:
                yield match.group(2), match.group(1), modifier.group(1), modifier.group(2), match.start()


def _check_constraining_modifiers(texts, flat):
    """rumoca 0.10.2 drops the modifiers of a constraining clause from a replaceable default that
    is not redeclared (the component keeps its own parameter values: a silent wrong model).  A
    ``final p = q`` there, q a parameter, must leave the component's p bound to q, not to a
    number: else refused, naming the declaration."""
    parameters = {v.name: v for v in flat.variables if v.kind == "parameter"}
    for path, text in texts:
        for component, type_name, name, value, offset in _constraining_modifiers(text):
            for full, v in parameters.items():
                prefix = full[:-len(f"{component}.{name}")]
                if (not (full == f"{component}.{name}" or full.endswith(f".{component}.{name}"))
                        or prefix + value not in parameters or not isinstance(v.binding, sympy.Number)):
                    continue
                line = text.count("\n", 0, offset) + 1
                raise ModelError(f"the constraining clause's modifier final {name} = {value} of the "
                                 f"replaceable {component} is not applied: rumoca {RUMOCA_VERSION} drops "
                                 f"it from a default that is not redeclared ({v.name} keeps "
                                 f"{float(v.binding):g}); redeclare it (redeclare {type_name} {component})",
                                 SourceLocation(str(path), line, library_path(path)))


def _first_provenance(obj):
    """The first provenance record with a source span inside a rumoca structure."""
    if isinstance(obj, dict):
        if "span" in obj and isinstance(obj["span"], dict):
            return obj
        items = obj.values()
    elif isinstance(obj, list):
        items = obj
    else:
        return None
    for item in items:
        found = _first_provenance(item)
        if found is not None:
            return found
    return None


def _add_residual(flat, value, loc):
    if isinstance(value, np.ndarray):
        for r in value.ravel():
            flat.equations.append(Equation(sympy.sympify(r), loc))
    elif _is_condition(value):
        raise ModelError("equation between Boolean expressions is not supported", loc)
    else:
        flat.equations.append(Equation(sympy.sympify(value), loc))
