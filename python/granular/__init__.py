"""granular: the DSMC-versus-MD workbench for the white-noise heated granular gas, from Python.

Submodules (compiled from the same C++ libraries as the ``granular`` CLI):

- ``granular.theory``: closed forms (``a2_hs``, ``a2_mm``, vectorised over numpy arrays) and the
  Sonine-moment equations (``steady``, ``evolve``), under the CLI's column names;
- ``granular.dsmc.Gas`` and ``granular.md.Simulation``: the engines with their own parameters,
  ``run_until(t)``, ``snapshot()`` (positions and velocities as numpy views, no copy) and, for MD,
  ``checkpoint()`` / ``load_checkpoint()``; long calls release the GIL, and MD honours Ctrl-C;
- ``granular.stats``: the shared statistics (Sonine coefficients, speed histograms and g(c),
  velocity correlations, means with standard errors), fed from any (N, 3) numpy arrays;
- ``granular.load(dir)``: a finished ``granular compare`` or ``reproduce`` directory as pandas
  DataFrames, with the run.json provenance attached.

Bad parameters raise ValueError with the same one-line message as the CLI.
"""

from ._granular import dsmc, md, stats, theory  # noqa: F401
from ._load import Run, load  # noqa: F401

__all__ = ["theory", "dsmc", "md", "stats", "load", "Run"]
