#!/usr/bin/env python3
"""The finite-size analysis (scripts/finite_size_analysis.py): the weighted fit recovers a known
slope within its SE, its SEs, covariance and chi2 are those of the scatter, the whole analysis run on
synthetic run files recovers the slope, and the committed data/finite_size.csv parses with the
documented columns (data/README.md). Plain python3 + numpy; runs in about a second.

Tolerances: every statistical check is at 3 SE of the quantity checked (fixed seeds, so the test is
deterministic; a correct fit would fail a check with probability 0.3 %). What they would miss: a
slope or intercept wrong by less than 3 of its SE, an SE formula wrong by less than ~3.4 % (3 x the
1/sqrt(2 R) relative SE of a standard deviation over R = 4000 replicas).
"""
import math
import os
import sys
import tempfile

try:
    import numpy as np
except ImportError:  # scripts/setup installs python3-numpy; without it the test is skipped
    print("numpy not importable: skipped")
    sys.exit(77)

source = os.environ.get("GRANULAR_SOURCE",
                        os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
sys.path.insert(0, os.path.join(source, "scripts"))
import finite_size_analysis as fsa  # noqa: E402

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


nu = 0.214
sizes = np.array([2000, 4000, 10000, 30000, 100000, 477500])
x = np.array([fsa.x_of("1/L", n, nu) for n in sizes])
se = np.full(len(sizes), 3e-4)  # the sweep's target SE per size
a_true, b_true = 0.08, 0.3  # a2_inf, and a slope in 1/L that gives +0.018 at N = 2000

# 1. One synthetic sweep: the fit recovers the slope and intercept within 3 SE.
rng = np.random.default_rng(19)
y = a_true + b_true * x + se * rng.standard_normal(len(x))
f = fsa.wls(x, y, se)
check(abs(f["b"] - b_true) <= 3 * f["se_b"], f"slope {f['b']:.4f} +- {f['se_b']:.4f} vs {b_true}")
check(abs(f["a"] - a_true) <= 3 * f["se_a"], f"a2_inf {f['a']:.5f} +- {f['se_a']:.5f} vs {a_true}")
check(f["dof"] == len(x) - 2, "dof = n - 2")

# 2. Over R replicas: the spread of the estimates is the SE the fit states, their correlation is
#    its covariance, and <chi2> = dof.
R = 4000
Y = a_true + b_true * x + se * rng.standard_normal((R, len(x)))
fits = [fsa.wls(x, yy, se) for yy in Y]
A = np.array([g["a"] for g in fits])
B = np.array([g["b"] for g in fits])
chi2 = np.array([g["chi2"] for g in fits])
rel = 3 / math.sqrt(2 * R)  # 3 x the relative SE of a sample standard deviation
check(abs(B.std(ddof=1) / f["se_b"] - 1) <= rel, f"sd(slope) / SE = {B.std(ddof=1) / f['se_b']:.4f}")
check(abs(A.std(ddof=1) / f["se_a"] - 1) <= rel, f"sd(a2_inf) / SE = {A.std(ddof=1) / f['se_a']:.4f}")
rho = f["cov"] / (f["se_a"] * f["se_b"])
rho_hat = np.corrcoef(A, B)[0, 1]
check(abs(rho_hat - rho) <= 3 * (1 - rho**2) / math.sqrt(R), f"corr {rho_hat:.4f} vs cov's {rho:.4f}")
dof = len(x) - 2
check(abs(chi2.mean() - dof) <= 3 * math.sqrt(2 * dof / R), f"<chi2> = {chi2.mean():.3f} vs dof {dof}")
check(abs(B.mean() - b_true) <= 3 * f["se_b"] / math.sqrt(R), f"<slope> = {B.mean():.5f} (unbiased)")

# 3. The whole analysis on synthetic run files (the CLI's csv after the sweep's comment lines): a
#    1/N truth with a slope of ~50 SE, so the 1/N model is chosen and recovered.
header = ("e,nu,particles,tc,T,T_se,nu_coll,nu_coll_se,a2,a2_se,a3,a3_se,a4,a4_se,a5,a5_se,"
          "pressure,pressure_se,collisions,kicks,seconds")
b_n = 30.0  # a2 = 0.05 + 30 / N: +0.015 at N = 2000, SE of the slope ~0.6
with tempfile.TemporaryDirectory() as d:
    runs = os.path.join(d, "runs")
    os.mkdir(runs)
    for n in sizes:
        a2 = 0.05 + b_n / n + 3e-4 * rng.standard_normal()
        with open(os.path.join(runs, f"e0.5_nu{nu}_N{n}.csv"), "w") as fh:
            fh.write(f"# command: granular md --particles {n} --nu {nu} --e 0.5 --snapshots 64 --seed 1\n")
            fh.write("# machine: test\n# units: ...\n" + header + "\n")
            fh.write(f"0.5,{nu},{n},0,1,0,1,0,{a2},3e-4,0,0,0,0,0,0,1,0,{n * 100},0,1.5\n")
    out_csv, out_md = os.path.join(d, "fs.csv"), os.path.join(d, "fs.md")
    rc = fsa.main(["--runs", runs, "--refs", f"{nu}:477500", "--csv", out_csv, "--md", out_md])
    check(rc == 0, "analysis exit code 0")
    (row,) = fsa.read_csv(out_csv)
    check(row["model"] == "1/N", f"model chosen {row['model']} (truth 1/N)")
    check(abs(row["slope"] - b_n) <= 3 * row["slope_se"], f"slope {row['slope']:.2f} +- {row['slope_se']:.2f}")
    check(abs(row["a2_inf"] - 0.05) <= 3 * row["a2_inf_se"], f"a2_inf {row['a2_inf']:.5f}")
    check((row["n_min"], row["n_max"], row["dof"]) == (2000, 477500, 4), "n_min, n_max, dof")
    check(not os.path.exists(out_csv + ".tmp"), "no temporary file left")

# 4. n_within_data on a constructed table (deterministic): 2000 is 2 SE off, the rest within 1 SE.
ref = {"N": 477500, "a2": 0.08, "a2_se": 3e-4}
rows = [ref] + [{"N": n, "a2": 0.08 + dv * math.hypot(3e-4, 3e-4), "a2_se": 3e-4}
                for n, dv in ((2000, 2.0), (4000, 0.9), (10000, -0.5), (30000, 0.2))]
check(fsa.n_within_data(rows, ref) == 4000, "smallest N within 1 SE of the reference: 4000")

# 5. Seeds: inverse-variance mean; two seeds 6 SE apart widen the SE by the Birge ratio
#    sqrt(chi2 / dof) = sqrt(18), which makes it half their difference (deterministic).
two = [{"e": 0.1, "nu": nu, "N": 1000, "a2": v, "a2_se": 1e-4, "snapshots": 10, "seconds": 1.0,
        "collisions": 1} for v in (0.0800, 0.0806)]
(c,) = fsa.combine(two)
check(abs(c["a2"] - 0.0803) < 1e-12 and abs(c["a2_se"] - 3e-4) < 1e-12, f"seeds: {c['a2']} +- {c['a2_se']}")
(c,) = fsa.combine([dict(two[0]), dict(two[0], a2=0.08005)])  # 0.35 SE apart: the SE is not narrowed
check(abs(c["a2_se"] - 1e-4 / math.sqrt(2)) < 1e-12, "seeds that agree keep the SE 1e-4 / sqrt(2)")

# 6. The committed table parses with the documented columns.
path = os.path.join(source, "data", "finite_size.csv")
with open(path) as fh:
    first = [l for l in fh if not l.startswith("#")][0].strip()
check(first == fsa.HEADER, f"data/finite_size.csv header is {fsa.HEADER}")
table = fsa.read_csv(path)
check(len(table) >= 2, f"{len(table)} rows")
for r in table:
    tag = f"e = {r['e']}, nu = {r['nu']}"
    check(r["kick_scheme"] == "sync" and r["kick_ratio"] == 10, f"{tag}: sync, R = 10")
    check(r["a2_inf_se"] > 0 and r["slope_se"] > 0, f"{tag}: SEs positive")
    check(abs(r["cov_a2_inf_slope"]) <= r["a2_inf_se"] * r["slope_se"] * 1.0001, f"{tag}: |cov| <= SE SE")
    check(2 <= r["n_min"] < r["n_max"] and r["dof"] >= 1 and r["chi2"] >= 0, f"{tag}: sizes and dof")
check({(0.1, 0.0429), (0.1, 0.214)} <= {(r["e"], r["nu"]) for r in table}, "e = 0.1 at both nu present")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all checks passed")
