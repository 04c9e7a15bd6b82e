"""Former home of the tube comparison; it lives in :mod:`servolab.regression.tube`.

Kept so that ``from servolab.tube import tube_check`` (the test suite's
``tube`` fixture) keeps working.
"""

from .regression.tube import TubeResult, tube_check

__all__ = ["tube_check", "TubeResult"]
