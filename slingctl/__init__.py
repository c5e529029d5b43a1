"""slingctl: simulate a slingshot spider's web launch through an FMU and report step-response metrics.

The physics lives in the FMU (``fmu_src/``, built by ``build_fmu.py``); this package drives it
through fmpy and turns launches into control-engineering numbers.
"""

from .equivalent import SecondOrderEstimate, equivalent_second_order
from .errors import SlingctlError
from .fielddata import FieldTrajectory, load_field_data
from .linearise import Mode, OperatingPoint, linearise
from .metrics import StepMetrics, step_metrics
from .parameters import PRESETS
from .simulator import Simulator
from .trajectory import Trajectory

__all__ = ["FieldTrajectory", "Mode", "OperatingPoint", "PRESETS", "SecondOrderEstimate",
           "Simulator", "SlingctlError", "StepMetrics", "Trajectory", "equivalent_second_order",
           "linearise", "load_field_data", "step_metrics"]
__version__ = "0.1.0"
