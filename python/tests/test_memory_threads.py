"""10^5 rows in memory bounded by the output table; two threads give what one after the
other gives."""

import json
import subprocess
import sys
import threading
import textwrap

import numpy as np
import pandas as pd

import crashsweep

#: Short runs (10 ms of pre-crash braking, 60 ms in all) so that 10^5 rows take seconds: the
#: memory is the table's whatever a row costs to integrate.
SHORT = {"schedule.t0_s": -0.01, "schedule.t_end_s": 0.05, "criteria.occupant_window_s": 0.04}


def test_a_hundred_thousand_rows_take_memory_bounded_by_the_output_table():
    script = textwrap.dedent(
        f"""
        import json, numpy as np, crashsweep

        def rss(field):
            for line in open("/proc/self/status"):
                if line.startswith(field):
                    return int(line.split()[1]) * 1024

        model = crashsweep.Model(backend="cpu", overrides={SHORT!r})
        model.evaluate(np.full((64, 1), 50.0), ["impact_speed_kmh"], cases=1, progress=False)
        X = np.linspace(40.0, 64.0, 100_000).reshape(-1, 1)
        before = rss("VmRSS")
        open("/proc/self/clear_refs", "w").write("5")  # peak RSS := current
        df = model.evaluate(X, ["impact_speed_kmh"], cases=1, progress=False)
        print(json.dumps({{"before": before, "peak": rss("VmHWM"), "table": int(df.memory_usage(deep=True).sum()),
                          "rows": len(df), "ok": int((df["status"] == "ok").sum())}}))
        """
    )
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    m = json.loads(p.stdout.strip().splitlines()[-1])
    assert m["rows"] == m["ok"] == 100_000
    grown = m["peak"] - m["before"]
    print("memory:", m, "grown", grown)
    # The table is written once, into the bytes object Python receives, and copied once into
    # pandas' block; besides it, one chunk of the sweep's 16,384 rows is in flight (their
    # parameters and outputs, about 2.6 KiB a row: 42 MiB measured). Nothing grows with the
    # rows but the table.
    chunk_bytes = 48 << 20
    assert grown <= 2 * m["table"] + chunk_bytes, m
    assert m["table"] >= 100_000 * 4 * 60


def test_two_models_in_two_threads_give_the_results_of_one_after_the_other():
    rng = np.random.default_rng(5)
    X = np.column_stack([rng.uniform(40, 64, 300), rng.uniform(1000, 1500, 300)])
    names = ["impact_speed_kmh", "mass_kg"]
    a, b = crashsweep.Model(backend="cpu"), crashsweep.Model(backend="cpu", overrides={"vehicle.cg_height_m": 0.55})
    seq = [a.evaluate(X, names, cases=1, progress=False), b.evaluate(X, names, cases=4, progress=False)]
    out = [None, None, None]

    def work(k, model, case):
        out[k] = model.evaluate(X, names, cases=case, progress=False)

    threads = [
        threading.Thread(target=work, args=(0, a, 1)),
        threading.Thread(target=work, args=(1, b, 4)),
        # A second thread on the same model takes its turn.
        threading.Thread(target=work, args=(2, a, 1)),
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    pd.testing.assert_frame_equal(out[0], seq[0])
    pd.testing.assert_frame_equal(out[1], seq[1])
    pd.testing.assert_frame_equal(out[2], seq[0])
    assert not out[0].equals(out[1])
