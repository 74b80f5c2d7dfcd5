"""`crashsweep.Model`: a base model config loaded once, rows of inputs evaluated into DataFrames."""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np
import pandas as pd

from . import _native
from ._native import ConfigError
from ._progress import Progress, ProgressArg, progress_callback
from ._runtime import ensure_runtime_dir

#: The inputs with their own propagation rules (MODEL.md section 7); every other input is a
#: numeric dotted key of the model config.
FIRST_CLASS = ("impact_speed_kmh", "mass_kg", "cg_height_m", "belt_total_stiffness_npm")

CasesArg = Union[None, int, Sequence[int], np.ndarray]


def toml_value(key: str, value: Any) -> str:
    """A Python value as the TOML literal `--set KEY=VALUE` takes."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if np.isnan(v):
            return "nan"
        if np.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(toml_value(key, v) for v in value) + "]"
    raise ConfigError(
        f"overrides: key `{key}`: {type(value).__name__} is no TOML value "
        "(give a number, a bool, a string or a list of them)"
    )


def sets_of(overrides: Optional[Mapping[str, Any]]) -> list:
    """`KEY=VALUE` strings of an overrides mapping (dotted model config keys)."""
    if overrides is None:
        return []
    if not isinstance(overrides, Mapping):
        raise ConfigError(f"overrides: must be a mapping of dotted keys to values (got {type(overrides).__name__})")
    return [f"{k}={toml_value(k, v)}" for k, v in overrides.items()]


@dataclass(frozen=True)
class RunResult:
    """One case of `Model.run`: its summary row and its time histories.

    `summary` has the columns of `Model.evaluate` (plus `case` first); `history` one row per
    output sample, `t_s` first (float32: a whole number of the f32 tick), the channels in
    display units as `histories/caseN.csv` has them, in the float type they were integrated in.
    """

    summary: pd.DataFrame
    history: pd.DataFrame


class Model:
    """A crash model config, checked once, evaluated on rows of inputs at the engine's speed.

    Parameters
    ----------
    config:
        Path of a model config (TOML, with its `base` chain), resolved against the caller's
        working directory; ``None`` is the paper's config shipped inside the package
        (`crashsweep.paper_config()` gives its text).
    overrides:
        Dotted model config keys and values set before anything runs, as `--set` does:
        ``{"vehicle.mass_kg": 1300, "options.abs_model": "ideal"}``.
    backend:
        ``"auto"`` (a working GPU adapter, else the CPU), ``"cpu"`` or ``"gpu"``.
    precision:
        The CPU path's float type, ``"f64"`` (the reference) or ``"f32"``; the GPU path
        integrates in f32.
    adapter:
        Part of a GPU adapter's name, to pick one of several (`crashsweep.devices()`).

    Notes
    -----
    `Params` (what a row resolves into) and `Outputs` (what it gives) are f32 structs on both
    paths, one layout for both by design. A row's f64 inputs set the config, the derivations
    (I_yy from the mass, e1 and e2 from the CG height, belt damping) run in f64, and every
    parameter is then rounded to f32 before it is integrated; every output is an f32 (the
    DataFrame's float columns are float32). Two inputs that round to the same parameters give
    the same outputs.

    A model is safe to use from several Python threads: calls on one model take turns on its
    backend, two models run at once, and the GIL is released while integrating.

    Raises `crashsweep.ConfigError` (a `ValueError`) for a bad config, override or argument,
    naming the file, the key and its valid range; `crashsweep.BackendError` when the backend
    asked for cannot be opened.
    """

    def __init__(
        self,
        config: Union[None, str, "os.PathLike[str]"] = None,
        overrides: Optional[Mapping[str, Any]] = None,
        backend: str = "auto",
        precision: str = "f64",
        adapter: Optional[str] = None,
    ) -> None:
        path = None if config is None else os.path.abspath(os.fspath(config))
        self._overrides = dict(overrides or {})
        if backend != "cpu":
            ensure_runtime_dir()
        self._native = _native.NativeModel(path, sets_of(overrides), backend, adapter, precision)
        if self._native.notice:
            warnings.warn(self._native.notice, RuntimeWarning, stacklevel=2)
        self._outputs = self._native.outputs()

    def __repr__(self) -> str:
        return f"crashsweep.Model({self.source!r}, backend={self.backend!r})"

    @property
    def source(self) -> str:
        """The config file the model was read from."""
        return self._native.source

    @property
    def backend(self) -> str:
        """What the rows run on, e.g. ``"cpu f64 (rayon, 16 threads)"``."""
        return self._native.backend

    @property
    def cases(self) -> pd.DataFrame:
        """The config's VDCS cases: `id` and `name`."""
        return pd.DataFrame(self._native.cases(), columns=["id", "name"])

    @property
    def config_toml(self) -> str:
        """The config as TOML, its `base` chain and overrides merged."""
        return self._native.config_toml()

    @property
    def inputs(self) -> pd.DataFrame:
        """Every input a row may set, with its valid range and unit.

        Columns: `name`, `kind` (``first_class``: with its propagation rule; ``key``: a number
        of the config by its dotted key; ``factor``: a list of numbers named whole, every element
        multiplied by the value; ``element``: one element ``key[i]``), `lo`, `hi`, `unit`, and
        `value`, the config's own (1 for a factor). ``case`` (the VDCS case) is given by
        `evaluate`'s `cases=` or as a column named ``case``.
        """
        return pd.DataFrame(
            self._native.inputs(), columns=["name", "kind", "lo", "hi", "unit", "value"]
        )

    @property
    def outputs(self) -> pd.DataFrame:
        """Every output column `evaluate` gives: `name`, `unit` and `kind` (``continuous`` or
        ``flag``): the metrics, then the config's risks and limit indicators."""
        return pd.DataFrame(self._outputs, columns=["name", "unit", "kind"])

    def evaluate(
        self,
        X: Union[np.ndarray, pd.DataFrame, Sequence[Sequence[float]]],
        names: Optional[Sequence[str]] = None,
        cases: CasesArg = None,
        progress: ProgressArg = None,
    ) -> pd.DataFrame:
        """Evaluate one scenario per row of `X`; one DataFrame row per row of `X`, in order.

        Parameters
        ----------
        X:
            An (n, d) array of floats, column j the input `names[j]`; a DataFrame's columns
            are its names when `names` is not given. A column named ``case`` is the VDCS case.
        names:
            First-class inputs (`FIRST_CLASS`, with their propagation rules) or dotted keys of
            the config (`Model.inputs` lists them).
        cases:
            The VDCS case of every row: one case id for all, or one per row. Needed when the
            config has several cases and `X` has no ``case`` column.
        progress:
            ``None``: a tqdm bar when tqdm is installed and the rows are many; ``False``: none;
            ``True``: a tqdm bar; a callable: ``progress(done, total)`` after every chunk.

        Returns
        -------
        pandas.DataFrame
            Every output column (`Model.outputs`; continuous as float32, flags as pandas'
            nullable boolean) and `status` (``ok``, or why the row failed: ``step_cap``,
            ``input_rejected``, ...). A failed row keeps its values where they exist and is
            flagged, never dropped; a refused row (an input outside its valid range) has none.
            ``df.attrs["rejected"]`` holds (row, reason) of the first refused rows.

        Ctrl-C stops it within a second (KeyboardInterrupt), leaving no thread behind.
        """
        x, names, case_ids = self._rows(X, names, cases)
        n = case_ids.shape[0]
        with Progress(progress, n, "evaluate") as bar:
            values, status, rejected = self._native.evaluate(
                x.tobytes(), list(names), case_ids.tobytes(), progress_callback(bar)
            )
        df = self._frame(values, np.frombuffer(status, dtype=np.uint32), n)
        df.attrs["rejected"] = rejected
        failed = int((df["status"] != "ok").sum())
        if failed:
            warnings.warn(
                f"{failed} of {n} rows failed (see the status column; none is dropped)",
                RuntimeWarning,
                stacklevel=2,
            )
        return df

    def run(
        self, case: int, overrides: Optional[Mapping[str, Any]] = None, **inputs: Any
    ) -> RunResult:
        """Run one case with its time histories, as `crashsweep run` does.

        `overrides` are dotted keys set on top of the model's (``{"vehicle.mass_kg": 1300}``
        sets the key alone); keyword `inputs` are first-class inputs, with their propagation
        rules (``mass_kg=1300`` also scales I_yy and the static loads).
        """
        unknown = [k for k in inputs if k not in FIRST_CLASS]
        if unknown:
            raise ConfigError(
                f"run: `{unknown[0]}` is no first-class input ({', '.join(FIRST_CLASS)}); "
                "give dotted keys in overrides={...}"
            )
        names = list(inputs)
        values = np.asarray([float(inputs[k]) for k in names], dtype=np.float64)
        summary, status, channels, rows, precision = self._native.run(
            int(case), sets_of(overrides), names, values.tobytes()
        )
        out = {"case": [int(case)]}
        for (name, _, kind), v in zip(self._outputs, summary):
            out[name] = _column(np.asarray([v], dtype=np.float32), kind)
        out["status"] = [_native.status_name(status)]
        h = np.frombuffer(rows, dtype=np.float64).reshape(len(channels), -1)
        dtype = np.float32 if precision == "f32" else np.float64
        # t_s is a whole number of ticks of the f32 tick on every path: an f32 grid value.
        history = pd.DataFrame(
            {c: h[j].astype(np.float32 if c == "t_s" else dtype) for j, c in enumerate(channels)}
        )
        return RunResult(pd.DataFrame(out), history)

    def _rows(self, X: Any, names: Optional[Sequence[str]], cases: CasesArg):
        """The row-major f64 inputs without a case column, their names and the u32 cases."""
        if isinstance(X, pd.DataFrame):
            if names is None:
                names = [str(c) for c in X.columns]
            X = X.to_numpy(dtype=np.float64)
        if names is None:
            raise ConfigError("evaluate: names: give the input of every column of X")
        names = list(names)
        for n in names:
            if not isinstance(n, str):
                raise ConfigError(f"evaluate: names: {n!r} is no string")
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise ConfigError(f"evaluate: names: `{dup}` given twice")
        try:
            x = np.asarray(X, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ConfigError(f"evaluate: X: not an array of numbers ({e})") from None
        if x.ndim == 1 and len(names) == 1:
            x = x.reshape(-1, 1)
        if x.ndim != 2 or x.shape[1] != len(names):
            raise ConfigError(
                f"evaluate: X: must be (n, {len(names)}), one column per name (got shape {x.shape})"
            )
        case_col = None
        if "case" in names:
            j = names.index("case")
            case_col = x[:, j]
            x = np.delete(x, j, axis=1)
            names.pop(j)
            if cases is not None:
                raise ConfigError("evaluate: cases: given both as a `case` column and as cases=")
        n = x.shape[0]
        case_ids = self._cases(case_col if case_col is not None else cases, n)
        return np.ascontiguousarray(x), names, case_ids

    def _cases(self, cases: CasesArg, n: int) -> np.ndarray:
        ids = self._native.cases()
        if cases is None:
            if len(ids) != 1:
                raise ConfigError(
                    f"evaluate: cases: {self.source} has {len(ids)} cases "
                    f"({', '.join(str(i) for i, _ in ids)}): give cases= (one id, or one per row) "
                    "or a `case` column"
                )
            return np.full(n, ids[0][0], dtype=np.uint32)
        c = np.asarray(cases)
        if c.ndim == 0:
            c = np.full(n, c)
        if c.shape != (n,):
            raise ConfigError(f"evaluate: cases: one per row: need {n}, got shape {c.shape}")
        if c.dtype.kind not in "iuf" or not np.all(np.isfinite(c)) or np.any(c != np.round(c)) or np.any(c < 0):
            raise ConfigError("evaluate: cases: must be whole case ids (see Model.cases)")
        return c.astype(np.uint32)

    def _frame(self, values: bytes, status: np.ndarray, n: int) -> pd.DataFrame:
        """The DataFrame of `evaluate`, from the column-major f32 block: numpy arrays, no
        per-row Python object."""
        block = np.frombuffer(values, dtype=np.float32).reshape(len(self._outputs), n)
        cols = {name: _column(block[j], kind) for j, (name, _, kind) in enumerate(self._outputs)}
        words, codes = np.unique(status, return_inverse=True)
        cols["status"] = pd.Categorical.from_codes(
            codes.reshape(-1), categories=[_native.status_name(int(w)) for w in words]
        )
        # The dict's arrays are views of an immutable bytes object: pandas copies them into
        # its own writable block.
        return pd.DataFrame(cols)


def _column(v: np.ndarray, kind: str):
    """A continuous column as float32 (NaN: no value); a flag as pandas' nullable boolean."""
    if kind == "flag":
        missing = np.isnan(v)
        return pd.arrays.BooleanArray(np.where(missing, False, v == 1.0), missing)
    return v


def paper_config() -> str:
    """The text of the paper's model config shipped inside the package (`Model(None)`)."""
    return _native.PAPER_TOML

