"""Regression testing against reference traces: ``servolab regress`` and a pytest helper.

* :mod:`~servolab.regression.tube` -- the tube comparison (MSL style);
* :mod:`~servolab.regression.compare` -- signal-by-signal comparison,
  :func:`assert_matches`;
* :mod:`~servolab.regression.references` -- reference CSVs with ``#``
  provenance lines;
* :mod:`~servolab.regression.cases` -- the TOML cases file and running a case;
* :mod:`~servolab.regression.update`, :mod:`~servolab.regression.report`,
  :mod:`~servolab.regression.junit`, :mod:`~servolab.regression.runner` --
  ``--update``, the HTML/PNG report, JUnit XML, the whole run.

Importing it loads neither scipy nor matplotlib nor the compiler (the
report and the FMU builds import them when used).
"""

from .cases import Case, CaseResult, load_cases, resolve_fmus, run_case, run_cases
from .compare import SignalComparison, Tolerance, assert_matches, compare
from .junit import write_junit
from .references import INDEPENDENT, REGRESSION, Reference, read_reference, write_reference
from .report import write_report
from .runner import regress
from .tube import TubeResult, tube_check
from .update import update_references

__all__ = ["tube_check", "TubeResult", "Tolerance", "SignalComparison", "compare", "assert_matches",
           "Reference", "read_reference", "write_reference", "INDEPENDENT", "REGRESSION",
           "Case", "CaseResult", "load_cases", "resolve_fmus", "run_case", "run_cases",
           "update_references", "write_report", "write_junit", "regress"]
