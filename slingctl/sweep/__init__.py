"""Parameter sweeps: many launches in parallel, one row of step metrics per parameter set.

>>> from slingctl.sweep import log_multiples, run_sweep          # doctest: +SKIP
>>> result = run_sweep(log_multiples("radial.stiffnessScale", 0.01, 100, 9),
...                    base="sim2", output="kr.csv")                # doctest: +SKIP
>>> result.to_dataframe()[["radial.stiffnessScale", "overshoot", "settling_time_relative"]]  # doctest: +SKIP

Designs (:mod:`.design`), one launch into a row (:mod:`.evaluate`), the worker side
(:mod:`.worker`), executors (:mod:`.executors`), the result file (:mod:`.store`), the driver
(:mod:`.runner`) and reading results back (:mod:`.results`) each live in their own module.
"""

from .design import axis, factorial, latin_hypercube, log_multiples, product, sobol
from .evaluate import OUTPUT_INTERVAL, RESULT_COLUMNS, LaunchSettings
from .executors import dask_client, process_pool
from .results import SweepResult, read_results
from .runner import run_sweep

__all__ = ["LaunchSettings", "OUTPUT_INTERVAL", "RESULT_COLUMNS", "SweepResult", "axis",
           "dask_client", "factorial", "latin_hypercube", "log_multiples", "process_pool",
           "product", "read_results", "run_sweep", "sobol"]
