"""Design sweeps on Dask: the driver (`engine`: submit, collect, journal), the journal
(`store`, SQLite), the result (`result`) and the config of one case (`case`). The case
function is the caller's (the `sweep` use case passes one that runs a command). Imports
`config`, `publish` and `errors`; `distributed` only here.
"""

from .case import with_values
from .engine import check_keys, plot_file_name, sweep
from .result import STATUSES, SweepResult, pareto
from .store import CaseStore

__all__ = [
    "STATUSES",
    "CaseStore",
    "SweepResult",
    "check_keys",
    "pareto",
    "plot_file_name",
    "sweep",
    "with_values",
]
