"""Shared set-up of the test suite.

The tests are grouped the way the code is: ``unit/`` (one module or function at a time),
``verification/`` (the physics against independent means: closed forms, quadrature,
minimisers, manufactured solutions, limits), ``cli/`` (commands, files, faults) and
``apps/`` (paper, sweep, studies).  ``runhelpers.py`` holds the helpers they share.

Markers (``pyproject.toml``): ``slow`` tests are left out of the default run
(``python -m pytest -m slow`` runs them); ``dask`` tests start real dask.distributed
processes and run by default (``-m "not dask"`` leaves them out).
"""

import sys
from pathlib import Path

# ``from runhelpers import ...`` from every group's folder.
sys.path.insert(0, str(Path(__file__).parent))
