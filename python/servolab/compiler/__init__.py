"""The Modelica back-end: rumoca's flat model to an FMI 2.0 FMU.

The passes run in this order, each a module with one job:

1. :mod:`.frontend` -- the only module that uses rumoca: parse, flatten and
   convert its DAE to a :class:`~.flatmodel.FlatModel` (sympy equations);
2. :mod:`.alias` -- eliminate ``a = b``, ``a = -b``, ``a = k*b``, ``a = c``;
3. :mod:`.index_reduction` -- Pantelides and dummy derivatives;
4. :mod:`.structure` -- matching and block lower-triangular (BLT) order;
5. :mod:`.causalize` -- assignments, torn linear blocks, nonlinear blocks;
6. :mod:`.pipeline` -- runs 2-5 and collects the :class:`~.pipeline.CompiledModel`;
7. :mod:`.codegen` and :mod:`.model_description` -- ``config.h``/``model.c`` and
   ``modelDescription.xml``;
8. :mod:`.packaging` -- compile with the fixed C runtime (``runtime/``) and zip
   the FMU; :mod:`.manifest` -- ``servolab build`` of ``fmus/manifest.toml``.
"""

from .manifest import BuildTarget, build_all, find_manifest, read_manifest
from .packaging import build_fmu

__all__ = ["build_fmu", "build_all", "find_manifest", "read_manifest", "BuildTarget"]
