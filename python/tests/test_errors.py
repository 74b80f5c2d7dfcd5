"""Every error is a Python exception that names what is wrong; none aborts the interpreter."""

import numpy as np
import pytest

import crashsweep


@pytest.fixture(scope="module")
def model():
    return crashsweep.Model(backend="cpu")


def test_config_error_is_a_value_error_naming_file_key_and_range(tmp_path):
    assert issubclass(crashsweep.ConfigError, ValueError)
    assert issubclass(crashsweep.BackendError, RuntimeError)
    with pytest.raises(crashsweep.ConfigError) as e:
        crashsweep.Model(overrides={"vehicle.mass_kg": 10.0})
    assert e.value.key == "vehicle.mass_kg"
    assert "[300, 5000] kg" in str(e.value) and "paper.toml" in e.value.source
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "missing.toml"\n')
    with pytest.raises(crashsweep.ConfigError, match="bad.toml"):
        crashsweep.Model(bad)
    with pytest.raises(crashsweep.ConfigError, match="cannot read config"):
        crashsweep.Model(tmp_path / "nowhere.toml")
    # A relative path is the caller's working directory's.
    with pytest.raises(crashsweep.ConfigError, match=str(tmp_path / "nowhere.toml")):
        import os

        cwd = os.getcwd()
        os.chdir(tmp_path)
        try:
            crashsweep.Model("nowhere.toml")
        finally:
            os.chdir(cwd)


def test_overrides_are_checked_by_key_and_type():
    with pytest.raises(crashsweep.ConfigError, match="vehicle.no_such_key"):
        crashsweep.Model(overrides={"vehicle.no_such_key": 1.0})
    with pytest.raises(crashsweep.ConfigError, match="options.abs_model"):
        crashsweep.Model(overrides={"options.abs_model": 3.0})
    with pytest.raises(crashsweep.ConfigError, match="no TOML value"):
        crashsweep.Model(overrides={"vehicle.mass_kg": object()})
    with pytest.raises(crashsweep.ConfigError, match="backend"):
        crashsweep.Model(backend="tpu")
    with pytest.raises(crashsweep.ConfigError, match="precision"):
        crashsweep.Model(precision="f16")


def test_evaluate_refuses_bad_names_shapes_and_cases_before_running(model):
    with pytest.raises(crashsweep.ConfigError, match="inputs.vehicle.mas_kg.*unknown parameter"):
        model.evaluate([[1.0]], ["vehicle.mas_kg"], cases=1)
    with pytest.raises(crashsweep.ConfigError, match=r"must be \(n, 2\)"):
        model.evaluate(np.zeros((3, 3)), ["mass_kg", "cg_height_m"], cases=1)
    with pytest.raises(crashsweep.ConfigError, match="has 6 cases"):
        model.evaluate([[1200.0]], ["mass_kg"])
    with pytest.raises(crashsweep.ConfigError, match="case 7 is not one of"):
        model.evaluate([[1200.0]], ["mass_kg"], cases=7)
    with pytest.raises(crashsweep.ConfigError, match="whole case ids"):
        model.evaluate([[1200.0, 1.5]], ["mass_kg", "case"])
    with pytest.raises(crashsweep.ConfigError, match="given twice"):
        model.evaluate([[1.0, 1.0]], ["mass_kg", "mass_kg"], cases=1)
    with pytest.raises(crashsweep.ConfigError, match="not an array of numbers"):
        model.evaluate([["heavy"]], ["mass_kg"], cases=1)


def test_a_value_outside_its_range_is_a_flagged_row_not_an_exception(model):
    with pytest.warns(RuntimeWarning, match="1 of 2 rows failed"):
        df = model.evaluate([[1200.0], [10.0]], ["mass_kg"], cases=1)
    assert list(df["status"]) == ["ok", "input_rejected"]
    assert np.isnan(df["hic15"][1]) and df["rear_wheel_lifted"].isna()[1]
    (row, reason), = df.attrs["rejected"]
    assert row == 1 and "vehicle.mass_kg" in reason and "[300, 5000] kg" in reason


def test_a_backend_that_cannot_open_is_a_backend_error():
    with pytest.raises(crashsweep.BackendError):
        crashsweep.Model(backend="gpu", adapter="no such adapter anywhere")
