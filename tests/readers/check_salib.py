"""Recompute a sensitivity run's Sobol indices with SALib from its design.csv.

usage: check_salib.py OUT_DIR

Reads design.csv and sobol.csv (and sobol2.csv) with pandas, drops the base rows with a failed
run (as crashsweep does), hands each group's output columns, in the file's (SALib's) row order,
to SALib.analyze.sobol.analyze, and checks S1, ST (and S2) against crashsweep's to 1e-9.
Exits 1 on a mismatch.
"""

import sys

import numpy as np
import pandas as pd
from SALib.analyze import sobol

out = sys.argv[1]
design = pd.read_csv(f"{out}/design.csv")
indices = pd.read_csv(f"{out}/sobol.csv")
try:
    second = pd.read_csv(f"{out}/sobol2.csv")
except FileNotFoundError:
    second = None
for col in ["S1", "S1_conf", "ST", "ST_conf"]:
    assert indices[col].dtype == np.float64, (col, indices[col].dtype)

params = list(indices["parameter"].drop_duplicates())
matrices = list(design["matrix"].drop_duplicates())
d = len(params)
calc_second = any(m.startswith("BA_") for m in matrices)
per_row = 2 * d + 2 if calc_second else d + 2
problem = {"num_vars": d, "names": params, "bounds": [[0.0, 1.0]] * d}
checked = 0
worst = 0.0
# How far the outputs' means lie from zero, in spreads: where sums of raw squares lose digits.
offset = 0.0
for group, runs in design.groupby("group", sort=False):
    bad_rows = set(runs.loc[runs["status"] != "ok", "base_row"])
    kept = runs[~runs["base_row"].isin(bad_rows)]
    assert len(kept) % per_row == 0
    for output in indices["output"].drop_duplicates():
        y = kept[output].to_numpy(dtype=np.float64)
        if not np.all(np.isfinite(y)) or np.var(y) == 0.0:
            continue
        si = sobol.analyze(
            problem, y, calc_second_order=calc_second, num_resamples=10, seed=1
        )
        mine = indices[(indices["group"] == group) & (indices["output"] == output)]
        mine = mine.set_index("parameter").loc[params]
        assert (mine["n_effective"] == len(kept) // per_row).all()
        for ours, theirs in [("S1", si["S1"]), ("ST", si["ST"])]:
            diff = np.max(np.abs(mine[ours].to_numpy() - np.asarray(theirs)))
            worst = max(worst, diff)
            if not diff < 1e-9:
                print(f"{group} {output} {ours}: crashsweep {mine[ours].tolist()} "
                      f"SALib {list(theirs)}")
                sys.exit(1)
        if calc_second:
            s2 = second[(second["group"] == group) & (second["output"] == output)]
            for _, r in s2.iterrows():
                j, k = params.index(r["parameter_1"]), params.index(r["parameter_2"])
                diff = abs(r["S2"] - si["S2"][j][k])
                worst = max(worst, diff)
                if not diff < 1e-9:
                    print(f"{group} {output} S2 {j},{k}: {r['S2']} vs SALib {si['S2'][j][k]}")
                    sys.exit(1)
        checked += 1
        offset = max(offset, abs(np.mean(y)) / np.std(y))
assert checked > 0, "no output checked"
print(f"SALib agrees on {checked} outputs of {out} (largest difference {worst:.2e}; "
      f"the largest mean is {offset:.1e} standard deviations)")
