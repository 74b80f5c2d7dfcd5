"""Oracle cases for crashsweep's ISO/TS 18571 rating (tests/iso18571.rs): signals at 10 kHz,
rated by TU Graz's public implementation, objective_rating_metrics. Writes JSON to the path
given: one case per entry, the two signals and the five ratings, unrounded."""
import json
import sys

import numpy as np
from objective_rating_metrics.rating import ISO18571

t = np.arange(0, 1501) * 1e-4  # 0 ..= 0.15 s at 10 kHz
rng = np.random.default_rng(18571)


def sine(scale=1.0, delay=0.0):
    return scale * np.sin(20 * (t - delay))


def pulse(peak, length, start=0.005):
    """A half-sine deceleration pulse, as a barrier test's."""
    phase = (t - start) / length
    return np.where((phase > 0) & (phase < 1), peak * np.sin(np.pi * np.clip(phase, 0, 1)), 0.0)


def damped(zeta, omega=80.0):
    return np.exp(-zeta * omega * t) * np.sin(omega * np.sqrt(1 - zeta**2) * t)


# The package README's two examples, built as it builds them (1,500 samples; the second cut to
# the common interval of two curves 10 ms apart): 0.713 and 0.815.
readme_t = np.arange(0, 0.150, 0.0001)
readme_sine = np.sin(readme_t * 20)

cases = {
    "readme_scaled_1.3": (readme_sine, readme_sine * 1.3),
    "readme_shifted_10ms": (readme_sine[100:], readme_sine[:-100]),
    "scaled_0.8": (sine(), sine(0.8)),
    "offset_0.1": (sine(), sine() + 0.1),
    "noise_0.05": (sine(), sine() + rng.normal(0, 0.05, t.size)),
    "noise_0.2": (sine(), sine() + rng.normal(0, 0.2, t.size)),
    "earlier_5ms": (sine(), sine(1.0, -0.005)),
    "late_25ms": (sine(), sine(1.0, 0.025)),
    "shift_and_scale": (sine(), sine(1.15, 0.004)),
    "pulse_longer": (pulse(30.0, 0.08), pulse(27.0, 0.09)),
    "pulse_late_noisy": (pulse(30.0, 0.08), pulse(30.0, 0.08, 0.009) + rng.normal(0, 1.0, t.size)),
    "damped": (damped(0.1), damped(0.2)),
    "damped_offset": (damped(0.1), damped(0.1) - 0.05),
    "decay_vs_line": (np.exp(-20 * t), np.clip(1 - 10 * t, 0, None)),
    "steps": (np.where(t > 0.05, 1.0, 0.0), np.where(t > 0.055, 0.9, 0.0)),
}

out = []
for name, (ref, cmp) in cases.items():
    tt = t[: ref.size]
    r = ISO18571(np.column_stack([tt, ref]), np.column_stack([tt, cmp]))
    out.append({
        "name": name,
        "reference": ref.tolist(),
        "comparison": cmp.tolist(),
        "corridor": r.corridor_rating(-1),
        "phase": r.phase_rating(-1),
        "magnitude": r.magnitude_rating(-1),
        "slope": r.slope_rating(-1),
        "overall": r.overall_rating(-1),
    })
with open(sys.argv[1], "w") as f:
    json.dump(out, f)
print(f"{len(out)} oracle cases from objective_rating_metrics")
