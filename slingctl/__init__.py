"""slingctl: simulate a slingshot spider's web launch through an FMU and report step-response metrics.

The physics lives in the FMU (``fmu_src/``, built by ``build_fmu.py``); this package drives it
through fmpy and turns launches into control-engineering numbers. Names are imported on first
use, so the CLI and sweep workers start without loading python-control and scipy.signal.
"""

from importlib import import_module

#: public name -> module that defines it
_EXPORTS = {
    "FieldTrajectory": "fielddata", "load_field_data": "fielddata",
    "fmu_path": "locate",
    "Mode": "linearise", "OperatingPoint": "linearise", "linearise": "linearise",
    "PRESETS": "parameters",
    "SecondOrderEstimate": "equivalent", "equivalent_second_order": "equivalent",
    "Simulator": "simulator",
    "SlingctlError": "errors",
    "StepMetrics": "metrics", "step_metrics": "metrics",
    "Trajectory": "trajectory",
}

__all__ = sorted(_EXPORTS)
__version__ = "0.1.0"


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'slingctl' has no attribute {name!r}")
    value = getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + __all__)
