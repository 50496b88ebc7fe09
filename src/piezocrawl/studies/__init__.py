"""Design studies at scale (issue #14): many configurations of a robot, one table.

- :mod:`.spec`: the spec file (base robot, fixed settings, varied parameters, design,
  outputs), validated;
- :mod:`.parameters`: what a parameter name means, one configuration (:class:`Case`)
  built from a row;
- :mod:`.designs`: grid, random, Latin-hypercube and Sobol designs;
- :mod:`.outputs`: the outputs registry and its evaluation;
- :mod:`.evaluate`: one chunk of rows evaluated (what a worker runs);
- :mod:`.writer`: chunk parts written as they finish, the final Parquet or CSV table;
- :mod:`.runner`: the sweep: chunks on a local process pool or a Dask cluster, resumed;
- :mod:`.sobol`: Sobol indices of a table's outputs (SALib);
- :mod:`.optimize_spec`, :mod:`.optimize`, :mod:`.optimize_files`: ``piezocrawl
  optimize``, the fastest design of a spec's ranges that stays robust (its spec, the
  Optuna search, the best robot and gait files and the trials table).

docs/studies.md describes the spec format, the outputs and the table; docs/optimize.md
the optimisation.
"""

from .designs import design_size, design_values
from .evaluate import evaluate_chunk, table_columns
from .outputs import OUTPUTS
from .parameters import Case, build_case
from .spec import Parameter, Spec, load_spec, spec_from_dict

__all__ = [
    "OUTPUTS",
    "Case",
    "Parameter",
    "Spec",
    "build_case",
    "design_size",
    "design_values",
    "evaluate_chunk",
    "load_spec",
    "spec_from_dict",
    "table_columns",
]
