"""Params and Outputs hold f32 on both paths: what is rounded, exactly."""

import numpy as np

import crashsweep


def test_outputs_are_f32_and_inputs_round_at_the_parameters():
    model = crashsweep.Model(backend="cpu")
    speed = 56.3
    # The f64 input sets the config; v0 = speed / 3.6 is derived in f64 and then rounded to an
    # f32 parameter. An input change far below that f32's resolution gives the same row...
    tiny = speed * 2.0**-40
    # ... and one of a few f32 ulps of v0 another.
    ulps = speed * 2.0**-20
    df = model.evaluate([[speed], [speed + tiny], [speed + ulps]], ["impact_speed_kmh"], cases=1)
    assert df["hic15"].dtype == np.float32 and df["max_deformation_m"].dtype == np.float32
    floats = [c for c in df.columns if df[c].dtype == np.float32]
    assert len(floats) >= 50
    a, b, c = (df.iloc[i][floats].to_numpy(np.float64) for i in range(3))
    np.testing.assert_array_equal(a, b)
    assert (a != c).any()
    # The reported impact speed is the f32 parameter v0 (m/s, rounded from speed / 3.6 in f64)
    # in km/h, rounded to f32 again: not the f32 of the input.
    v0 = np.float32(speed / 3.6)
    assert df["impact_speed_kmh"][0] == np.float32(float(v0) * 3.6)
    assert df["impact_speed_kmh"][0] != np.float32(speed)


def test_f32_on_the_cpu_is_a_different_integration_with_the_same_layout():
    f64 = crashsweep.Model(backend="cpu", precision="f64").evaluate([[56.0]], ["impact_speed_kmh"], cases=1)
    f32 = crashsweep.Model(backend="cpu", precision="f32").evaluate([[56.0]], ["impact_speed_kmh"], cases=1)
    assert list(f64.columns) == list(f32.columns)
    assert (f32["status"] == "ok").all()
    rel = abs(float(f32["max_deformation_m"][0]) / float(f64["max_deformation_m"][0]) - 1.0)
    assert 0.0 <= rel < 1e-3
