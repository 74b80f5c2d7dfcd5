"""SALib's workflow with crashsweep as the model: X = sample(problem), Y = model(X),
analyze(problem, Y)."""

import numpy as np
import pandas as pd
import pytest
from SALib.analyze import sobol as sobol_analyze
from SALib.sample import sobol as sobol_sample

import crashsweep
from conftest import CONFIGS, write_config


@pytest.fixture(scope="module")
def default_study(tmp_path_factory, cli):
    """The default sensitivity study through the command line, with its design.csv."""
    d = tmp_path_factory.mktemp("study")
    text = (CONFIGS / "sensitivity_default.toml").read_text().replace("design_csv = false", "design_csv = true")
    config = write_config(d / "study.toml", text)
    cli("sensitivity", config, "--out", d / "out", "--backend", "cpu")
    return pd.read_csv(d / "out" / "design.csv"), pd.read_csv(d / "out" / "sobol.csv")


def test_the_cli_design_through_evaluate_gives_the_cli_sobol_indices(default_study):
    design, sobol = default_study
    inputs = [c for c in design.columns if c.startswith("input_")]
    names = [c[len("input_"):] for c in inputs]
    model = crashsweep.Model(backend="cpu")
    df = model.evaluate(design[inputs].to_numpy(), names, progress=False)
    assert (df["status"] == "ok").all()
    # The rows are the CLI's scenarios: every output exactly as design.csv holds it.
    for col in model.outputs["name"]:
        if model.outputs.set_index("name").loc[col, "kind"] == "continuous":
            np.testing.assert_array_equal(df[col].to_numpy(), design[col].to_numpy(np.float32), err_msg=col)
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    checked = 0
    for output, rows in sobol[sobol["group"] == "all"].groupby("output", sort=False):
        y = df[output].to_numpy(np.float64)
        if not np.isfinite(y).all() or np.var(y) == 0.0:
            continue
        si = sobol_analyze.analyze(problem, y, calc_second_order=False, print_to_console=False, seed=1)
        for _, r in rows.iterrows():
            j = names.index(r["parameter"])
            assert abs(si["S1"][j] - r["S1"]) <= 1e-12, (output, r["parameter"], "S1", si["S1"][j], r["S1"])
            assert abs(si["ST"][j] - r["ST"]) <= 1e-12, (output, r["parameter"], "ST", si["ST"][j], r["ST"])
            checked += 1
    assert checked >= 5 * 50


def test_a_study_from_salibs_own_sampler_runs_end_to_end():
    problem = {
        "num_vars": 3,
        "names": ["impact_speed_kmh", "mass_kg", "belt_total_stiffness_npm"],
        "bounds": [[40.0, 64.0], [1000.0, 1500.0], [70000.0, 130000.0]],
    }
    X = sobol_sample.sample(problem, 64, calc_second_order=False, seed=3)
    model = crashsweep.Model(backend="cpu")
    Y = model.evaluate(X, problem["names"], cases=1, progress=False)
    assert len(Y) == len(X) == 64 * 5
    assert (Y["status"] == "ok").all()
    si = sobol_analyze.analyze(problem, Y["max_deformation_m"].to_numpy(np.float64), calc_second_order=False, seed=1)
    # The front's deformation is the crash energy: impact speed drives it, far above the belts.
    assert np.argmax(si["ST"]) == 0
    assert si["ST"][0] > 0.5 > si["ST"][2]
