"""slingctl: simulate a slingshot spider's web launch through an FMU and report step-response metrics.

The physics lives in the FMU (``fmu_src/``, built by ``build_fmu.py``); this package drives it
through fmpy and turns launches into control-engineering numbers.
"""

from .errors import SlingctlError
from .fielddata import FieldTrajectory, load_field_data
from .metrics import StepMetrics, step_metrics
from .parameters import PRESETS
from .simulator import Simulator
from .trajectory import Trajectory

__all__ = ["FieldTrajectory", "PRESETS", "Simulator", "SlingctlError", "StepMetrics",
           "Trajectory", "load_field_data", "step_metrics"]
__version__ = "0.1.0"
