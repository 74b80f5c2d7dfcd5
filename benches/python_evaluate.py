"""`Model.evaluate` of the default sweep's 10,000 scenarios against `crashsweep sweep` of the
same config, alternated in one run on the same backend (issue 26: within 5 %).

    python benches/python_evaluate.py [--backend cpu|gpu] [--rounds 3]

The scenarios are the sweep's own (its scenarios.csv, written once before the timed runs), so
both do the same work; the evaluated outputs are checked equal to scenarios.csv. Timed: the
whole `crashsweep sweep` process (the default config: no scenarios.csv) against
`crashsweep.Model(...)` plus `evaluate` plus the DataFrame. Prints seconds, scenarios per
second and the ratio, with the CPU model and the adapter.
"""

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

import crashsweep

REPO = Path(__file__).resolve().parents[1]
EXE = Path(os.environ.get("CRASHSWEEP_BIN", REPO / "target" / "release" / "crashsweep"))


def cpu_model() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--backend", default="cpu", choices=["cpu", "gpu"])
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    config = REPO / "configs" / "sweep_default.toml"
    tmp = Path(tempfile.mkdtemp(prefix="bench-evaluate-"))
    listed = tmp / "listed.toml"
    listed.write_text(
        config.read_text()
        .replace("scenarios_csv = false", "scenarios_csv = true")
        .replace('base = "paper.toml"', f'base = "{(REPO / "configs" / "paper.toml").as_posix()}"')
    )
    subprocess.run([EXE, "sweep", listed, "--out", tmp / "listed", "--backend", a.backend, "--progress", "off"],
                   check=True, capture_output=True)
    scenarios = pd.read_csv(tmp / "listed" / "scenarios.csv")
    inputs = [c for c in scenarios.columns if c.startswith("input_")]
    X = scenarios[inputs].rename(columns=lambda c: c[len("input_"):])
    X.insert(0, "case", scenarios["case"])
    n = len(X)

    sweep_s, eval_s = [], []
    for k in range(a.rounds):
        t = time.perf_counter()
        subprocess.run([EXE, "sweep", config, "--out", tmp / f"sweep{k}", "--backend", a.backend, "--progress", "off"],
                       check=True, capture_output=True)
        sweep_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        model = crashsweep.Model(backend=a.backend)
        df = model.evaluate(X, progress=False)
        eval_s.append(time.perf_counter() - t)
        print(f"round {k + 1}: sweep {sweep_s[-1]:.2f} s, evaluate {eval_s[-1]:.2f} s", flush=True)
    # The same scenarios: every continuous output as scenarios.csv holds it.
    for c, kind in zip(model.outputs["name"], model.outputs["kind"]):
        if kind == "continuous":
            np.testing.assert_array_equal(df[c].to_numpy(), scenarios[c].to_numpy(np.float32), err_msg=c)
    s, e = statistics.median(sweep_s), statistics.median(eval_s)
    print(f"cpu: {cpu_model()} ({os.cpu_count()} threads); backend: {model.backend}")
    print(f"{n} scenarios, median of {a.rounds}: crashsweep sweep {s:.2f} s ({n / s:.0f} scenarios/s), "
          f"Model.evaluate {e:.2f} s ({n / e:.0f} scenarios/s); evaluate / sweep = {e / s:.3f}")


if __name__ == "__main__":
    sys.exit(main())
