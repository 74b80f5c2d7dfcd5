"""The six paper cases through `evaluate` and `run` equal `crashsweep paper`'s files exactly."""

import numpy as np
import pandas as pd
import pytest

import crashsweep


@pytest.fixture(scope="module")
def paper(tmp_path_factory, cli, repo):
    out = tmp_path_factory.mktemp("paper") / "out"
    cli("paper", "--config", repo / "configs" / "paper.toml", "--out", out, "--backend", "cpu")
    return out


def assert_row_equal(row: pd.Series, expected: pd.Series, kinds: dict, where: str):
    for name, kind in kinds.items():
        e, v = expected[name], row[name]
        if kind == "flag":
            assert bool(v) == (str(e).lower() == "true" or e is True or e == 1), (where, name, v, e)
        elif pd.isna(e):
            assert pd.isna(v), (where, name, v)
        else:
            # summary.csv writes each f32 as its shortest decimal: read back, it is the f32.
            assert np.float32(v) == np.float32(e), (where, name, v, e)


def test_evaluate_of_the_six_cases_equals_the_paper_summary(paper):
    summary = pd.read_csv(paper / "summary.csv")
    model = crashsweep.Model(backend="cpu")
    cases = model.cases["id"].to_numpy()
    df = model.evaluate(np.empty((len(cases), 0)), [], cases=cases)
    kinds = dict(zip(model.outputs["name"], model.outputs["kind"]))
    # `paper` records every case's history, and the recorder's dense output costs right-hand
    # sides of its own: that counter alone differs from an unrecorded row (`run`, which
    # records, gives it exactly; below).
    del kinds["rhs_evals"]
    assert (df["rhs_evals"] < summary["rhs_evals"]).all()
    assert list(summary["case"]) == list(cases)
    for k, case in enumerate(cases):
        assert df["status"][k] == summary["status"][k]
        assert_row_equal(df.iloc[k], summary.iloc[k], kinds, f"case {case}")


def test_run_gives_the_summary_and_the_history_of_the_paper_job(paper):
    summary = pd.read_csv(paper / "summary.csv")
    model = crashsweep.Model(backend="cpu")
    kinds = dict(zip(model.outputs["name"], model.outputs["kind"]))
    for case in (1, 4):
        r = model.run(case)
        assert_row_equal(r.summary.iloc[0], summary[summary["case"] == case].iloc[0], kinds, f"case {case}")
        history = pd.read_csv(paper / "histories" / f"case{case}.csv")
        assert list(r.history.columns) == list(history.columns)
        np.testing.assert_array_equal(r.history["t_s"].to_numpy(), history["t_s"].to_numpy(np.float32))
        channels = history.columns[1:]
        np.testing.assert_array_equal(r.history[channels].to_numpy(), history[channels].to_numpy())


def test_run_takes_first_class_inputs_with_their_rules_and_dotted_overrides():
    model = crashsweep.Model(backend="cpu")
    heavy = model.run(1, mass_kg=1400.0).summary
    # The same through evaluate: the first-class rule (I_yy scaled with the mass) both ways.
    same = model.evaluate([[1400.0]], ["mass_kg"], cases=1)
    assert heavy["max_deformation_m"][0] == same["max_deformation_m"][0]
    # The dotted key alone leaves I_yy as it is: another vehicle, another pitch.
    bare = model.run(1, overrides={"vehicle.mass_kg": 1400.0}).summary
    assert bare["max_pitch_deg"][0] != heavy["max_pitch_deg"][0]
    with pytest.raises(crashsweep.ConfigError, match="no first-class input"):
        model.run(1, vehicle_mass=3.0)
