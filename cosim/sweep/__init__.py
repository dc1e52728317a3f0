"""Parameter studies: sweeps of co-simulations on Dask, from one machine to a cluster.

    python -m cosim.sweep studies/where-cvt-wins.toml [--scheduler tcp://HOST:8786] [--resume]

- study.py reads a study file (base scenario, systems, factors, design) into its cases,
  checking every name and value first;
- design.py makes the design points (grid, Latin hypercube, table);
- worker.py is what runs on a Dask worker (the FMU files, given once; a batch of cases);
- runner.py runs the cases on a cluster, in batches of about a second of work per Dask task,
  and appends them to the table (table.py) as they finish; report.py draws the heat map and
  the Pareto scatter and writes the summary.
"""
# (the plots, cosim.sweep.report, are not imported here: the workers import this package and
# need no matplotlib)
from .runner import ClusterError, Outcome, run_study, table_path
from .study import Study, StudyError, load
from .table import TableError

__all__ = ["ClusterError", "Outcome", "Study", "StudyError", "TableError", "load", "run_study",
           "table_path"]
