"""crashsweep: full-frontal vehicle-to-barrier crash scenarios from Python.

A 4-DoF vehicle dynamics and crash model (front rails, extendable bumper, suspension with
under-pitch control, ABS, pre-crash braking) driving a 3-body occupant, in six VDCS control
cases, integrated on the CPU (rayon) or a GPU (wgpu), through the engine's evaluation seam:

    >>> import crashsweep
    >>> model = crashsweep.Model()                       # the paper's config
    >>> df = model.evaluate([[56.0, 1200.0]], ["impact_speed_kmh", "mass_kg"], cases=1)
    >>> df[["hic15", "chest_clip3ms_g", "status"]]

`Model(...).evaluate(X, names)` is SALib's `model(X)`: an (n, d) array in, one DataFrame row per
row out. `sweep`, `sensitivity` and `calibrate` run the command line's jobs on a config file
and give their tables as DataFrames; `verify` compares the GPU path against the CPU reference;
`devices` lists the GPU adapters. Errors are `ConfigError` (a `ValueError`: bad input, named by
file and key) and `BackendError`. docs/PYTHON.md in the repository has more.
"""

# The extension first: on a CPU without the build's instruction set it raises ImportError
# with the rebuild command before anything else is loaded.
from . import _native
from ._native import BackendError, ConfigError, __version__
from ._jobs import (
    CalibrationResult,
    Result,
    SensitivityResult,
    SweepResult,
    VerifyResult,
    calibrate,
    devices,
    sensitivity,
    sweep,
    verify,
)
from ._model import FIRST_CLASS, Model, RunResult, paper_config

__all__ = [
    "BackendError",
    "CalibrationResult",
    "ConfigError",
    "FIRST_CLASS",
    "Model",
    "Result",
    "RunResult",
    "SensitivityResult",
    "SweepResult",
    "VerifyResult",
    "__version__",
    "calibrate",
    "devices",
    "paper_config",
    "sensitivity",
    "sweep",
    "verify",
]
