"""Ctrl-C stops a long evaluate within a second and leaves nothing running; progress reaches
a callback or a tqdm bar."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np

import crashsweep


def test_ctrl_c_stops_a_long_evaluate_within_a_second_and_leaves_no_thread_working():
    script = textwrap.dedent(
        """
        import json, os, sys, time, numpy as np, crashsweep

        def threads():
            return len(os.listdir("/proc/self/task"))

        def cpu_s():
            f = open("/proc/self/stat").read().rsplit(")", 1)[1].split()
            return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")

        # As in a terminal or Jupyter: a process started in the background of a shell (CI's)
        # inherits SIGINT ignored, and Python then installs no handler of its own.
        import signal
        signal.signal(signal.SIGINT, signal.default_int_handler)

        model = crashsweep.Model(backend="cpu")
        model.evaluate(np.full((8, 1), 50.0), ["impact_speed_kmh"], cases=1, progress=False)
        warm = threads()
        started = []

        def progress(done, total):
            if not started:
                started.append(time.monotonic())
                print("started", flush=True)

        X = np.linspace(40.0, 64.0, 1_000_000).reshape(-1, 1)  # about 20 minutes of work
        try:
            model.evaluate(X, ["impact_speed_kmh"], cases=1, progress=progress)
        except KeyboardInterrupt:
            stopped = time.monotonic()
            c0 = cpu_s()
            time.sleep(0.5)
            print(json.dumps({"stopped": stopped, "idle_cpu_s": cpu_s() - c0,
                              "threads": threads(), "warm": warm}), flush=True)
            sys.exit(0)
        sys.exit(3)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "started"
        time.sleep(0.5)
        sent = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=30)
    finally:
        # Never leave the 20-minute evaluation running when the test fails.
        p.kill()
        p.wait()
    assert p.returncode == 0
    m = json.loads(out.strip().splitlines()[-1])
    assert m["stopped"] - sent < 1.0, m
    # Nothing goes on integrating behind it: the process idles, with the threads it had.
    assert m["idle_cpu_s"] < 0.05, m
    assert m["threads"] == m["warm"], m


def test_progress_reaches_a_callback_after_every_chunk_up_to_the_total():
    model = crashsweep.Model(backend="cpu")
    seen = []
    X = np.linspace(40.0, 64.0, 400).reshape(-1, 1)
    model.evaluate(X, ["impact_speed_kmh"], cases=1, progress=lambda d, n: seen.append((d, n)))
    assert len(seen) >= 2
    assert all(n == 400 for _, n in seen)
    done = [d for d, _ in seen]
    assert done == sorted(done) and done[-1] == 400


def test_progress_true_shows_a_tqdm_bar(capsys):
    model = crashsweep.Model(backend="cpu")
    model.evaluate(np.full((100, 1), 50.0), ["impact_speed_kmh"], cases=1, progress=True)
    err = capsys.readouterr().err
    assert "evaluate" in err and "100/100" in err


def test_an_exception_in_the_callback_stops_the_evaluation_and_reaches_the_caller():
    model = crashsweep.Model(backend="cpu")

    def fail(done, total):
        raise ZeroDivisionError("from the callback")

    try:
        model.evaluate(np.full((100, 1), 50.0), ["impact_speed_kmh"], cases=1, progress=fail)
    except ZeroDivisionError as e:
        assert "from the callback" in str(e)
    else:
        raise AssertionError("the callback's exception was lost")
    # The model still works afterwards.
    assert (model.evaluate([[50.0]], ["impact_speed_kmh"], cases=1)["status"] == "ok").all()
