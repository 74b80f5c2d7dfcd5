"""Sweeps, sensitivity studies, calibrations, `verify` and the adapters, from Python.

Each job runs the library's own job (the one the command line calls) into a private directory
that lives as long as its result object; the result's tables are DataFrames of that
directory's CSV files, and `save(dir)` writes the same files the command line writes.
"""

from __future__ import annotations

import json
import os
import tempfile
import weakref
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Union

import pandas as pd

from . import _native
from ._model import sets_of
from ._runtime import ensure_runtime_dir

PathArg = Union[str, "os.PathLike[str]"]


class Result:
    """A finished job's output directory, read as DataFrames.

    `tables` maps each CSV file's name without ``.csv`` (``summary``, ``sobol``, ...) to its
    DataFrame, read when first asked for; every table is also an attribute
    (``result.sobol``). `manifest` is manifest.json as a dict; `files` every file by its path
    relative to the directory.
    """

    #: The output kind (the command that writes it).
    kind = ""

    def __init__(self, finished: tuple, tmp: tempfile.TemporaryDirectory) -> None:
        path, units, failed, unit, backend = finished
        self._tmp = tmp
        self._finalizer = weakref.finalize(self, tmp.cleanup)
        #: Where the files are now (a private directory, removed with this object).
        self.path: str = os.fspath(path)
        #: Runs (scenarios, design rows, candidates) and how many failed.
        self.runs: int = units
        self.failed: int = failed
        #: What `runs` counts.
        self.unit: str = unit
        #: What it ran on.
        self.backend: str = backend
        self._tables: Dict[str, pd.DataFrame] = {}

    def __repr__(self) -> str:
        return (
            f"<crashsweep.{type(self).__name__}: {self.runs} {self.unit}(s), {self.failed} failed, "
            f"tables {', '.join(self.table_names)}>"
        )

    @property
    def files(self) -> List[str]:
        """Every file of the output, relative to its directory."""
        out = []
        for root, _, names in os.walk(self.path):
            for n in names:
                out.append(os.path.relpath(os.path.join(root, n), self.path))
        return sorted(out)

    @property
    def table_names(self) -> List[str]:
        """The names of the top-level CSV files, without ``.csv``."""
        return sorted(f[:-4] for f in os.listdir(self.path) if f.endswith(".csv"))

    def table(self, name: str) -> pd.DataFrame:
        """The CSV file `name` (``"sobol"`` or ``"sobol.csv"``) as a DataFrame."""
        stem = name[:-4] if name.endswith(".csv") else name
        if stem not in self._tables:
            path = os.path.join(self.path, stem + ".csv")
            if not os.path.isfile(path):
                raise KeyError(f"{stem}.csv: not in this output ({', '.join(self.table_names)})")
            self._tables[stem] = pd.read_csv(path)
        return self._tables[stem]

    @property
    def tables(self) -> Dict[str, pd.DataFrame]:
        """Every top-level CSV file as a DataFrame, by name."""
        return {n: self.table(n) for n in self.table_names}

    @property
    def manifest(self) -> Dict[str, Any]:
        """manifest.json: the config, the backend, timings, counts of failures."""
        with open(os.path.join(self.path, "manifest.json"), encoding="utf-8") as f:
            return json.load(f)

    def __getattr__(self, name: str) -> pd.DataFrame:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self.table(name)
        except KeyError:
            raise AttributeError(f"{type(self).__name__} has no table or attribute {name!r}") from None

    def save(self, dir: PathArg, force: bool = False) -> str:
        """Write the output's files into `dir`, as the command line writes them: whole or not
        at all; an existing `dir` only with `force`, and then only an output of the same kind
        (results are never replaced by something else). Returns the directory."""
        return os.fspath(_native.save_output(self.path, os.path.abspath(os.fspath(dir)), self.kind, force))


class SweepResult(Result):
    """A Monte Carlo sweep: `summary` (statistics of every output by case), `exceedance`,
    `risk`, `histograms`, `failures`, and `scenarios` when the config asks for it."""

    kind = "sweep"


class SensitivityResult(Result):
    """A sensitivity study: `sobol` (S1, ST with intervals), `sobol2`, `convergence`,
    `morris` or `grid` by method, `design` when the config asks for it, `failures`."""

    kind = "sensitivity"


class CalibrationResult(Result):
    """A calibration: `candidates` (every candidate with its objective), `fit` (each target
    at the base and at the fit), `profiles`, `correlations`, `identifiability`, `curves`; and
    `calibrated_toml`, the fitted model config."""

    kind = "calibrate"

    @property
    def calibrated_toml(self) -> str:
        """calibrated.toml: the base config with the fitted values (`Model` reads it)."""
        with open(os.path.join(self.path, "calibrated.toml"), encoding="utf-8") as f:
            return f.read()


def _run(native_job, result_type, config: PathArg, backend: Optional[str], precision: str):
    config = os.path.abspath(os.fspath(config))
    if backend != "cpu":
        ensure_runtime_dir()
    tmp = tempfile.TemporaryDirectory(prefix="crashsweep-")
    try:
        finished = native_job(config, os.path.join(tmp.name, "out"), backend, precision)
    except BaseException:
        tmp.cleanup()
        raise
    return result_type(finished, tmp)


def sweep(config: PathArg, backend: Optional[str] = None, precision: str = "f64") -> SweepResult:
    """Run a sweep config (`crashsweep sweep CONFIG`) whole; `backend` overrides the config's
    (``"auto"``, ``"cpu"``, ``"gpu"``). The GIL is released while it runs."""
    return _run(_native.run_sweep, SweepResult, config, backend, precision)


def sensitivity(config: PathArg, backend: Optional[str] = None, precision: str = "f64") -> SensitivityResult:
    """Run a sensitivity config (`crashsweep sensitivity CONFIG`) whole."""
    return _run(_native.run_sensitivity, SensitivityResult, config, backend, precision)


def calibrate(config: PathArg, backend: Optional[str] = None, precision: str = "f64") -> CalibrationResult:
    """Run a calibration config (`crashsweep calibrate CONFIG`)."""
    return _run(_native.run_calibration, CalibrationResult, config, backend, precision)


@dataclass(frozen=True)
class VerifyResult:
    """`verify`: whether every metric of the GPU path held its tolerance against the CPU
    reference, and the report `crashsweep verify` prints."""

    passed: bool
    report: str

    def __bool__(self) -> bool:
        return self.passed

    def __str__(self) -> str:
        return self.report


def verify(
    n: int = 1000,
    seed: int = 1,
    config: Optional[PathArg] = None,
    overrides: Optional[Mapping[str, Any]] = None,
    reference: str = "f64",
) -> VerifyResult:
    """`crashsweep verify`: `n` random scenarios (all cases over MODEL.md section 7's ranges)
    on the GPU and on the CPU reference (`reference`: ``"f64"`` or ``"f32"``), every metric
    compared. Raises `BackendError` without a GPU adapter (`devices()` lists them)."""
    path = None if config is None else os.path.abspath(os.fspath(config))
    ensure_runtime_dir()
    passed, report = _native.verify(int(n), int(seed), path, sets_of(overrides), reference)
    return VerifyResult(passed, report)


def devices() -> pd.DataFrame:
    """The GPU adapters wgpu sees: `name`, `backend`, `device_type`, `driver`, `shader_f64`
    (empty without a GPU driver)."""
    ensure_runtime_dir()
    return pd.DataFrame(
        _native.devices(), columns=["name", "backend", "device_type", "driver", "shader_f64"]
    )
