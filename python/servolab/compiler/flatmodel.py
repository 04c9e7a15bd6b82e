"""The flat model: servolab's front-end independent intermediate form.

A front-end (today :mod:`servolab.compiler.frontend`, wrapping rumoca) turns Modelica
source into a :class:`FlatModel`: scalar variables, scalar residual equations
``0 = residual`` over sympy expressions, and the relations that generate
events.  Every later stage of the compiler works on this form only.

Conventions
-----------
* Every scalar variable has a real-valued sympy symbol; ``der(x)`` has a
  symbol of its own, found through :attr:`FlatModel.derivative_of`.
* Boolean values are stored as 0/1 reals.
* A relation that generates events (one not under ``noEvent``) appears in the
  equations as the boolean symbol of its :class:`Relation`, whose value the
  runtime freezes between events.
"""

from dataclasses import dataclass, field
from pathlib import PurePath

import sympy

__all__ = ["SourceLocation", "Variable", "Equation", "Relation", "WhenAssignment", "Assertion", "FlatModel",
           "TIME"]

#: The independent variable.
TIME = sympy.Symbol("time", real=True)


@dataclass(frozen=True)
class SourceLocation:
    """A place in a Modelica source file.

    Attributes
    ----------
    file : str
        The file as the front-end read it (absolute or relative to the working
        directory); error messages name it so that the user finds the file.
    line : int
        1-based line number.
    library_path : str or None
        The file relative to its library root (the first parent folder that is
        not a Modelica package, e.g. ``ServoLab/Machines/DCMotor.mo``; for a
        file outside any package its name).  Everything written into an FMU
        uses this form, so that FMUs do not depend on where the sources live.
    """

    file: str
    line: int
    library_path: str | None = field(default=None, compare=False)

    def __str__(self) -> str:
        return f"{self.file}:{self.line}"

    def relative(self) -> str:
        """``library_path:line``: the location independent of where the library lives.

        Returns
        -------
        str
            E.g. ``ServoLab/Machines/DCMotor.mo:25``; without a `library_path`,
            the file's name and the line.
        """
        name = self.library_path or PurePath(self.file.replace("\\", "/")).name
        return f"{name}:{self.line}"


@dataclass
class Variable:
    """A scalar variable of the flat model.

    Attributes
    ----------
    name : str
        Modelica name of the scalar, e.g. ``motor.inductor.i`` or ``x[2]``.
    kind : str
        ``'parameter'``, ``'constant'``, ``'input'``, ``'continuous'`` or
        ``'discrete'``.
    type : str
        ``'Real'``, ``'Integer'`` or ``'Boolean'``.
    causality : str
        Declared causality: ``'parameter'``, ``'input'``, ``'output'`` or
        ``'local'``.
    symbol : sympy.Symbol
        The symbol standing for the variable in expressions.
    binding : sympy.Expr or None
        Binding equation (``parameter Real k = 2*R``) of parameters.
    start : sympy.Expr or None
        The ``start`` attribute.
    fixed : bool or None
        The ``fixed`` attribute.
    unit : str or None
        The ``unit`` attribute.
    description : str
        The description string of the declaration.
    min, max, nominal : float or None
        The attributes of the same names.
    state_select : str
        ``stateSelect`` in lower case: ``'never'``, ``'avoid'``, ``'default'``,
        ``'prefer'`` or ``'always'``.
    location : SourceLocation or None
        The declaration.
    """

    name: str
    kind: str
    type: str
    causality: str
    symbol: sympy.Symbol
    binding: sympy.Expr | None = None
    start: sympy.Expr | None = None
    fixed: bool | None = None
    unit: str | None = None
    description: str = ""
    min: float | None = None
    max: float | None = None
    nominal: float | None = None
    state_select: str = "default"
    location: SourceLocation | None = None

    @property
    def top_level(self) -> bool:
        """True for variables declared in the model itself, not in a component."""
        return "." not in self.name.split("[", 1)[0]


@dataclass
class Equation:
    """A scalar equation ``0 = residual``.

    Attributes
    ----------
    residual : sympy.Expr
        Zero when the equation holds.
    location : SourceLocation or None
        Where the equation is written.
    order : int
        How often index reduction differentiated it (0: as written).
    """

    residual: sympy.Expr
    location: SourceLocation | None = None
    #: How often this equation was differentiated by index reduction.
    order: int = 0


@dataclass
class Relation:
    """A relation ``lhs op rhs`` that generates events.

    Attributes
    ----------
    op : str
        One of ``>``, ``>=``, ``<``, ``<=``.
    lhs, rhs : sympy.Expr
        The two sides.
    symbol : sympy.Symbol
        Stands for the relation's (frozen) value in the equations.
    location : SourceLocation or None
        Where it is written.
    """

    op: str
    lhs: sympy.Expr
    rhs: sympy.Expr
    symbol: sympy.Symbol
    location: SourceLocation | None = None

    @property
    def indicator(self) -> sympy.Expr:
        """Event indicator: positive where the relation holds (up to equality for >=/<=)."""
        if self.op in (">", ">="):
            return self.lhs - self.rhs
        return self.rhs - self.lhs

    def __str__(self):
        return f"{self.lhs} {self.op} {self.rhs}"


@dataclass
class WhenAssignment:
    """``when trigger then target = expr; end when;`` for one discrete variable.

    ``triggers`` lists the conditions of the clause (``when {a, b}`` has two);
    the assignment runs when any of them becomes true.  A trigger is a sympy
    boolean expression, or the string ``"initial"`` for ``initial()``.
    Clauses are kept in source order; for one target the first firing wins.

    Attributes
    ----------
    target : sympy.Symbol
        The discrete variable assigned.
    expr : sympy.Expr
        Its new value.
    triggers : list
        The conditions (sympy booleans or ``"initial"``).
    location : SourceLocation or None
        The when-equation.
    """

    target: sympy.Symbol
    expr: sympy.Expr
    triggers: list[sympy.Basic | str]
    location: SourceLocation | None = None


@dataclass
class Assertion:
    """``assert(condition, message, level)``: `condition` must hold.

    ``level`` is ``'error'`` (the simulation stops) or ``'warning'`` (logged
    when the condition starts to fail, the simulation goes on).

    Attributes
    ----------
    condition : sympy.Basic
        Must be true.
    message : str
        Shown when it is not.
    level : str
        ``'error'`` or ``'warning'``.
    location : SourceLocation or None
        The assert() call.
    """

    condition: sympy.Basic
    message: str
    level: str = "error"
    location: SourceLocation | None = None


@dataclass
class FlatModel:
    """A flattened, scalarized model.

    Attributes
    ----------
    name : str
        Qualified model name.
    description : str
        The model's description string.
    variables : list of Variable
        Every scalar.
    equations : list of Equation
        ``0 = residual`` each.
    relations : list of Relation
        The relations that generate events.
    derivative_of : dict
        der(x) symbol -> x symbol.
    when_assignments : list of WhenAssignment
        Assignments of discrete variables in when-equations.
    pre_of : dict
        pre(x) symbol -> x symbol.
    assertions : list of Assertion
        The assert() calls.
    experiment : dict
        DefaultExperiment attributes and the ``__servolab(solver=...)`` choice.
    location : SourceLocation or None
        The model's declaration.
    source_files : list of str
        The files it was compiled from, as the front-end read them.
    """

    name: str
    description: str = ""
    variables: list[Variable] = field(default_factory=list)
    equations: list[Equation] = field(default_factory=list)
    relations: list[Relation] = field(default_factory=list)
    #: der(x) symbol -> x symbol
    derivative_of: dict[sympy.Symbol, sympy.Symbol] = field(default_factory=dict)
    #: assignments of discrete variables in when-equations
    when_assignments: list[WhenAssignment] = field(default_factory=list)
    #: pre(x) symbol -> x symbol
    pre_of: dict[sympy.Symbol, sympy.Symbol] = field(default_factory=dict)
    assertions: list[Assertion] = field(default_factory=list)
    #: DefaultExperiment attributes from the experiment annotation (numbers; ``solver``: a name)
    experiment: dict[str, float | str] = field(default_factory=dict)
    location: SourceLocation | None = None
    #: Source files the model was compiled from, as the front-end read them
    #: (never written into an FMU)
    source_files: list[str] = field(default_factory=list)

    def variable(self, name: str) -> Variable:
        """The variable called `name`.

        Parameters
        ----------
        name : str
            Modelica name of the scalar.

        Returns
        -------
        Variable

        Raises
        ------
        KeyError
            If there is none.
        """
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)
