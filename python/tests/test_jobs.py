"""sweep, sensitivity and calibrate from Python: the command line's jobs, their tables as
DataFrames, `save` writing the command line's files by its rules; verify and devices."""

import filecmp
import os
from pathlib import Path

import pandas as pd
import pytest

import crashsweep
from conftest import CONFIGS, write_config

SWEEP = """
[sweep]
base = "paper.toml"
n = 120
seed = 11
plan = "lhs"
backend = "cpu"
scenarios_csv = true
batch_size = 0
histogram_bins = 20

[inputs.case]
dist = "discrete"
values = [1, 4]

[inputs.impact_speed_kmh]
dist = "uniform"
lo = 45.0
hi = 60.0
"""


def same_files(a: Path, b: Path, skip=("manifest.json",)):
    """Every file of `a` is in `b` with the same bytes (the manifests hold timings)."""
    names = sorted(str(p.relative_to(a)) for p in a.rglob("*") if p.is_file())
    assert names == sorted(str(p.relative_to(b)) for p in b.rglob("*") if p.is_file())
    for n in names:
        if os.path.basename(n) not in skip:
            assert filecmp.cmp(a / n, b / n, shallow=False), n
    return names


def test_a_sweep_gives_its_tables_and_saves_the_files_of_the_command_line(tmp_path, cli):
    config = write_config(tmp_path / "sweep.toml", SWEEP)
    result = crashsweep.sweep(config)
    assert isinstance(result, crashsweep.SweepResult)
    assert result.runs == 120 and result.failed == 0 and result.backend.startswith("cpu f64")
    assert {"summary", "exceedance", "scenarios"} <= set(result.table_names)
    assert len(result.scenarios) == 120 and isinstance(result.summary, pd.DataFrame)
    assert result.manifest["scenarios"] == 120
    cli("sweep", config, "--out", tmp_path / "cli")
    saved = result.save(tmp_path / "saved")
    names = same_files(tmp_path / "cli", Path(saved))
    assert "scenarios.csv" in names
    # Never over results without force; never over another kind's output even with it.
    with pytest.raises(crashsweep.ConfigError, match="exists"):
        result.save(tmp_path / "saved")
    result.save(tmp_path / "saved", force=True)
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "mine.txt").write_text("keep")
    with pytest.raises(crashsweep.ConfigError):
        result.save(tmp_path / "notes", force=True)
    assert (tmp_path / "notes" / "mine.txt").read_text() == "keep"
    cli("paper", "--config", CONFIGS / "paper.toml", "--out", tmp_path / "paper", "--backend", "cpu")
    with pytest.raises(crashsweep.ConfigError, match="paper"):
        result.save(tmp_path / "paper", force=True)
    # The private directory goes with the result.
    private = result.path
    del result
    assert not os.path.exists(private)


def test_a_sensitivity_study_and_a_calibration_give_their_tables(tmp_path):
    study = tmp_path / "ishigami.toml"
    study.write_text('[sensitivity]\nseed = 2\nmethod = "sobol"\nmodel = "ishigami"\nn = 256\nresamples = 50\n')
    s = crashsweep.sensitivity(study)
    sobol = s.sobol
    assert set(sobol["parameter"]) == {"x1", "x2", "x3"}
    x1 = sobol[(sobol["parameter"] == "x1")]["S1"].iloc[0]
    assert 0.2 < x1 < 0.45  # Ishigami's S1 of x1 is 0.314
    text = (CONFIGS / "examples" / "calibrate_pulse.toml").read_text()
    text = text.replace('base = "../paper.toml"', f'base = "{(CONFIGS / "paper.toml").as_posix()}"')
    text = text.replace("budget = 600", "budget = 80").replace("restarts = 2", "restarts = 0")
    text = text.replace('file = "pulse_', f'file = "{(CONFIGS / "examples").as_posix()}/pulse_')
    (tmp_path / "cal.toml").write_text(text)
    c = crashsweep.calibrate(tmp_path / "cal.toml", backend="cpu")
    assert isinstance(c, crashsweep.CalibrationResult)
    # The budget is the search's; the profiles' points come on top of it.
    assert len(c.candidates) == c.runs > 80
    assert "force_scale = " in c.calibrated_toml
    model = crashsweep.Model(Path(c.path) / "calibrated.toml", backend="cpu")
    assert (model.evaluate([[55.0]], ["impact_speed_kmh"], cases=1)["status"] == "ok").all()
    with pytest.raises(crashsweep.ConfigError, match="bad.toml: key `calibration.budget`"):
        (tmp_path / "bad.toml").write_text(text.replace("budget = 80", "budget = -1"))
        crashsweep.calibrate(tmp_path / "bad.toml")


def test_devices_and_verify():
    d = crashsweep.devices()
    assert list(d.columns) == ["name", "backend", "device_type", "driver", "shader_f64"]
    if d.empty:
        if os.environ.get("CRASHSWEEP_REQUIRE_GPU") == "1":
            pytest.fail("CRASHSWEEP_REQUIRE_GPU=1 and wgpu sees no adapter")
        print("SKIP verify: no GPU adapter (install mesa-vulkan-drivers for lavapipe)")
        with pytest.raises(crashsweep.BackendError):
            crashsweep.verify(n=10)
        return
    v = crashsweep.verify(n=24, seed=3)
    assert v.passed and bool(v) and "verify: PASS" in v.report
