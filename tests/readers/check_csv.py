"""Read a sweep's CSV files as a pandas or DuckDB user would, and check what they get.

Usage: check_csv.py SWEEP_DIR
Exits non-zero with a message on the first broken expectation."""
import sys, os, math
import pandas as pd
import duckdb

d = sys.argv[1]
path = lambda f: os.path.join(d, f)
fail = lambda msg: sys.exit(f"check_csv: {msg}")

# --- pandas -------------------------------------------------------------------------------
from pandas._libs.parsers import STR_NA_VALUES
sc = pd.read_csv(path("scenarios.csv"))
statuses = set(sc["status"].dropna())
if sc["status"].isna().any():
    fail(f"pandas reads {sc['status'].isna().sum()} status cells as missing")
for word in ["ok", "non_finite", "v0_not_converged", "energy_residual", "input_rejected"]:
    if word in STR_NA_VALUES:
        fail(f"status `{word}` is one of pandas' missing-value words")
for want in ["ok", "input_rejected", "energy_residual"]:
    if not any(want in s.split("+") for s in statuses):
        fail(f"no `{want}` row in the test sweep: {statuses}")
counts = sc["status"].value_counts()
if counts.sum() != len(sc):
    fail(f"value_counts() sees {counts.sum()} of {len(sc)} rows")

summary = pd.read_csv(path("summary.csv"))
metrics = list(summary["metric"].unique())
# Counts (the solver's steps and right-hand sides) are whole numbers, written without a
# fraction; pandas holds them as float all the same where failed rows leave cells empty.
whole = set(summary.loc[summary["unit"] == "count", "metric"])
for m in metrics:
    if sc[m].dtype.kind not in ("fi" if m in whole else "f"):
        fail(f"pandas types scenarios.csv column {m} as {sc[m].dtype}, not float")
    if m in whole and not (sc[m].dropna() % 1 == 0).all():
        fail(f"count column {m} holds a fraction")
for c in ["mean", "sd", "min", "p50", "max"]:
    if summary[c].dtype.kind != "f":
        fail(f"pandas types summary.csv column {c} as {summary[c].dtype}")
# Counts are integers and probabilities floats: each table has one kind of row (a risk curve's
# row once left k empty in a shared table, and pandas read every k as a float).
exceed = pd.read_csv(path("exceedance.csv"))
for c in ["n", "k"]:
    if exceed[c].dtype.kind != "i":
        fail(f"pandas types exceedance.csv column {c} as {exceed[c].dtype}, not int")
for c in ["limit", "p_exceed", "ci_low", "ci_high"]:
    if exceed[c].dtype.kind != "f":
        fail(f"pandas types exceedance.csv column {c} as {exceed[c].dtype}, not float")
risk = pd.read_csv(path("risk.csv"))
if risk["n"].dtype.kind != "i":
    fail(f"pandas types risk.csv column n as {risk['n'].dtype}, not int")
for c in ["mean_risk", "risk_se"]:
    if risk[c].dtype.kind != "f":
        fail(f"pandas types risk.csv column {c} as {risk[c].dtype}, not float")
# Every cell is written, but an estimate of a group with no valid scenario (n = 0: here the
# EB cases, whose energy check fails): no mean, no risk, no proportion.
for name, table, estimates in [
    ("exceedance.csv", exceed, ["p_exceed"]),
    ("risk.csv", risk, ["mean_risk", "risk_se"]),
]:
    filled = [c for c in table.columns if c not in estimates]
    if table[filled].isna().any().any():
        fail(f"an empty cell in {name} outside its estimates")
    if table.loc[table["n"] > 0, estimates].isna().any().any():
        fail(f"an empty estimate in {name} of a group with valid scenarios")
    if table.loc[table["n"] == 0, estimates].notna().any().any():
        fail(f"an estimate in {name} of a group with no valid scenario")
if not (risk["n"] == 0).any():
    fail("the test expects a group with no valid scenario (the EB cases' energy check)")

# Recompute the statistics from the rows: the values are f32 (read them as such), the
# statistics f64 of exactly those values.
ok = pd.read_csv(path("scenarios.csv"), dtype={m: "float32" for m in metrics})
ok = ok[ok["status"] == "ok"]
worst_mean = worst_sd = 0.0
checked = 0
for _, row in summary[summary["group"] == "all"].iterrows():
    x = ok[row["metric"]].dropna().astype("float64")
    if len(x) != row["n"]:
        fail(f"{row['metric']}: {len(x)} values in scenarios.csv, n = {row['n']} in summary.csv")
    if len(x) < 2:
        continue
    scale = max(abs(row["mean"]), 1e-300)
    worst_mean = max(worst_mean, abs(math.fsum(x) / len(x) - row["mean"]) / scale)
    if row["sd"] > 0:
        worst_sd = max(worst_sd, abs(x.std(ddof=1) - row["sd"]) / row["sd"])
    if row["min"] != x.min() or row["max"] != x.max():
        fail(f"{row['metric']}: min/max {x.min()}/{x.max()} vs {row['min']}/{row['max']}")
    checked += 1
if checked < 40:
    fail(f"only {checked} metrics recomputed")
if worst_mean > 1e-13:
    fail(f"a mean recomputed from scenarios.csv differs by {worst_mean:.2e} relative")
if worst_sd > 1e-6:
    fail(f"an sd recomputed from scenarios.csv differs by {worst_sd:.2e} relative")
print(f"pandas: {len(sc)} rows, statuses {sorted(statuses)}; {checked} metrics recomputed: "
      f"mean within {worst_mean:.1e}, sd within {worst_sd:.1e}")

# --- DuckDB -------------------------------------------------------------------------------
con = duckdb.connect()
def types(f):
    rows = con.execute(f"DESCRIBE SELECT * FROM read_csv_auto('{path(f)}')").fetchall()
    return {r[0]: r[1] for r in rows}
t = types("scenarios.csv")
for m in metrics:
    want = "BIGINT" if m in whole else "DOUBLE"
    if t[m] != want:
        fail(f"DuckDB types scenarios.csv column {m} as {t[m]}, not {want}")
if t["status"] != "VARCHAR" or t["scenario"] != "BIGINT":
    fail(f"DuckDB: status {t['status']}, scenario {t['scenario']}")
for c in [c for c in t if c.startswith("exceeds_")]:
    if t[c] != "BOOLEAN":
        fail(f"DuckDB types flag {c} as {t[c]}")
t = types("summary.csv")
for c in ["mean", "sd", "min", "p01", "p50", "p99", "max"]:
    if t[c] != "DOUBLE":
        fail(f"DuckDB types summary.csv column {c} as {t[c]}")
t = types("exceedance.csv")
for c in ["p_exceed", "ci_low", "ci_high", "limit"]:
    if t[c] != "DOUBLE":
        fail(f"DuckDB types exceedance.csv column {c} as {t[c]}")
for c in ["n", "k"]:
    if t[c] != "BIGINT":
        fail(f"DuckDB types exceedance.csv column {c} as {t[c]}, not BIGINT")
t = types("risk.csv")
for c in ["mean_risk", "risk_se"]:
    if t[c] != "DOUBLE":
        fail(f"DuckDB types risk.csv column {c} as {t[c]}")
if t["n"] != "BIGINT":
    fail(f"DuckDB types risk.csv column n as {t['n']}, not BIGINT")
t = types("histograms.csv")
for c in ["bin_lo", "bin_hi"]:
    if t[c] != "DOUBLE":
        fail(f"DuckDB types histograms.csv column {c} as {t[c]}")
n_status = con.execute(
    f"SELECT count(*) FROM read_csv_auto('{path('scenarios.csv')}') WHERE status IS NULL").fetchone()[0]
if n_status:
    fail(f"DuckDB reads {n_status} status cells as NULL")
mean_db = con.execute(
    f"SELECT avg(hic15) FROM read_csv_auto('{path('scenarios.csv')}') WHERE status = 'ok'").fetchone()[0]
mean_sum = float(summary[(summary["group"] == "all") & (summary["metric"] == "hic15")]["mean"].iloc[0])
if abs(mean_db - mean_sum) > 1e-6 * abs(mean_sum):
    fail(f"DuckDB's avg(hic15) {mean_db} vs summary.csv {mean_sum}")
print("duckdb: every float column DOUBLE, flags BOOLEAN, no status read as NULL")
