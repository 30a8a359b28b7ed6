#!/usr/bin/env python3
"""Analysis of the finite-size sweep of MD a2 (scripts/finite-size; issue 19, item 3).

Reads the run files OUT/runs/*.csv (each the output of `granular md --format csv`, after two
comment lines naming the command and the machine), combines the seeds of each (e, nu, N) by
inverse-variance weights (the SE widened by the Birge ratio when the seeds disagree), and per (e, nu) point fits a2(N) = a2_inf + slope * x(N) by weighted
least squares on a2 +- SE, with x = 1/N and with x = 1/L (L = (N pi / (6 nu))^(1/3), the box side
in sigma). SEs and the covariance are those of the weights, (X^T W X)^-1, not rescaled by chi2
(the per-size SEs come from independent batches, granular/compare/stats/batch_means.hpp); chi2/dof says whether
the model is consistent with them. Writes
  --csv  the fits in the format of data/finite_size.csv (data/README.md): one row per point,
         the model of the smaller chi2 (equal dof);
  --md   the per-size table, both fits, and the smallest N within 1 SE of the reference box.

Usage: finite_size_analysis.py --runs DIR --refs NU:N,... --csv FILE --md FILE
                               [--kick-scheme sync] [--kick-ratio 10]
"""
import argparse
import glob
import math
import os
import sys
from datetime import datetime, timezone

import numpy as np

HEADER = ("e,nu,kick_scheme,kick_ratio,model,a2_inf,a2_inf_se,slope,slope_se,cov_a2_inf_slope,"
          "n_min,n_max,chi2,dof")
COLUMNS = HEADER.split(",")


def box_side(n, nu):
    """L = (N pi / (6 nu))^(1/3) [sigma], from nu = N pi sigma^3 / (6 L^3) (docs/physics.md)."""
    return (n * math.pi / (6.0 * nu)) ** (1.0 / 3.0)


def x_of(model, n, nu):
    return 1.0 / n if model == "1/N" else 1.0 / box_side(n, nu)


def wls(x, y, se):
    """Weighted least squares of y = a + b x with weights 1/se^2.

    Returns dict(a, b, se_a, se_b, cov, chi2, dof): the estimates, their SEs and covariance from
    (X^T W X)^-1 (the input SEs taken as known), chi2 = sum ((y - a - b x) / se)^2, dof = n - 2.
    """
    x, y, se = (np.asarray(v, dtype=float) for v in (x, y, se))
    if len(x) < 2:
        raise ValueError("a straight-line fit needs at least 2 points")
    w = 1.0 / se**2
    X = np.column_stack([np.ones_like(x), x])
    C = np.linalg.inv(X.T @ (w[:, None] * X))
    a, b = C @ (X.T @ (w * y))
    r = (y - a - b * x) / se
    return {"a": float(a), "b": float(b), "se_a": math.sqrt(C[0, 0]), "se_b": math.sqrt(C[1, 1]),
            "cov": float(C[0, 1]), "chi2": float(r @ r), "dof": len(x) - 2}


def read_run(path):
    """One run file: the CSV row of `granular md --format csv`, plus the command's --snapshots."""
    meta, lines = {}, []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            if line.startswith("# command:"):
                meta["command"] = line[len("# command:"):].strip()
            elif line.startswith("# machine:"):
                meta["machine"] = line[len("# machine:"):].strip()
            elif not line.startswith("#"):
                lines.append(line)
    if len(lines) != 2:
        raise ValueError(f"{path}: expected a header and one row, found {len(lines)} lines")
    row = dict(zip(lines[0].split(","), lines[1].split(",")))
    words = meta.get("command", "").split()
    opt = {words[i]: words[i + 1] for i in range(len(words) - 1) if words[i].startswith("--")}
    return {"e": float(row["e"]), "nu": float(row["nu"]), "N": int(row["particles"]),
            "a2": float(row["a2"]), "a2_se": float(row["a2_se"]), "seconds": float(row["seconds"]),
            "collisions": int(float(row["collisions"])), "snapshots": int(opt.get("--snapshots", 0)),
            "interval": float(opt.get("--interval", "nan")), "seed": int(opt.get("--seed", 0)),
            "machine": meta.get("machine", ""), "command": meta.get("command", ""), "file": path}


def combine(runs):
    """Per (e, nu, N): inverse-variance mean of the seeds' a2, its SE, summed cost."""
    out = {}
    for r in runs:
        out.setdefault((r["e"], r["nu"], r["N"]), []).append(r)
    table = []
    for (e, nu, n), rs in sorted(out.items()):
        w = np.array([1.0 / r["a2_se"] ** 2 for r in rs])
        y = np.array([r["a2"] for r in rs])
        a2 = float(np.sum(w * y) / np.sum(w))
        # Seeds that scatter more than their SEs say (chi2 / dof > 1) widen the SE by the Birge
        # ratio sqrt(chi2 / dof): the batch SE of one run misses fluctuations slower than its batches.
        chi2 = float(np.sum(w * (y - a2) ** 2))
        birge = math.sqrt(chi2 / (len(rs) - 1)) if len(rs) > 1 else 1.0
        table.append({"e": e, "nu": nu, "N": n, "a2": a2,
                      "a2_se": float(max(1.0, birge) / math.sqrt(np.sum(w))), "seeds_chi2": chi2,
                      "seeds": len(rs), "snapshots": sum(r["snapshots"] for r in rs),
                      "seconds": sum(r["seconds"] for r in rs),
                      "collisions": sum(r["collisions"] for r in rs), "L": box_side(n, nu)})
    return table


def n_within_data(rows, ref):
    """Smallest measured N such that it and every larger N agree with the reference-box a2 within
    1 SE of the difference, sqrt(SE(N)^2 + SE(ref)^2)."""
    best = ref["N"]
    for r in sorted(rows, key=lambda r: -r["N"]):
        if r["N"] == ref["N"]:
            continue
        if abs(r["a2"] - ref["a2"]) <= math.hypot(r["a2_se"], ref["a2_se"]):
            best = r["N"]
        else:
            break
    return best


def n_within_fit(fit, model, nu, ref):
    """Smallest N at which the fitted finite-size part differs from the reference box's by at most
    the reference run's SE: |slope| (x(N) - x(ref)) <= SE(ref). None when the slope is not resolved
    (|slope| < 2 SE), since the fit then gives no N below which a2 changes."""
    b = fit["b"]
    if abs(b) < 2 * fit["se_b"]:
        return None
    x = x_of(model, ref["N"], nu) + ref["a2_se"] / abs(b)
    if model == "1/N":
        return 1.0 / x
    return 6.0 * nu / math.pi / x**3  # N = 6 nu L^3 / pi at L = 1/x


def analyse(runs, refs, kick_scheme, kick_ratio):
    table = combine(runs)
    points = sorted({(r["e"], r["nu"]) for r in table}, key=lambda p: (p[0], -p[1]))
    result = []
    for e, nu in points:
        rows = [r for r in table if r["e"] == e and r["nu"] == nu]
        nref = next((n for q, n in refs if abs(q - nu) < 1e-9), None)
        ref = next((r for r in rows if r["N"] == nref), None)
        p = {"e": e, "nu": nu, "rows": rows, "ref": ref, "fits": {}, "kick_scheme": kick_scheme,
             "kick_ratio": kick_ratio}
        if len(rows) >= 3:
            for model in ("1/N", "1/L"):
                p["fits"][model] = wls([x_of(model, r["N"], nu) for r in rows], [r["a2"] for r in rows],
                                       [r["a2_se"] for r in rows])
            p["model"] = min(p["fits"], key=lambda m: p["fits"][m]["chi2"])
        if ref is not None:
            p["n_data"] = n_within_data(rows, ref)
            if "model" in p:
                p["n_fit"] = n_within_fit(p["fits"][p["model"]], p["model"], nu, ref)
        result.append(p)
    return result


def write_csv(path, result, source):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        for line in source:
            f.write(f"# {line}\n")
        f.write(HEADER + "\n")
        for p in result:
            if "model" not in p:
                continue
            m = p["model"]
            fit = p["fits"][m]
            ns = [r["N"] for r in p["rows"]]
            f.write(f"{p['e']:g},{p['nu']:g},{p['kick_scheme']},{p['kick_ratio']:g},{m},{fit['a']:.6g},"
                    f"{fit['se_a']:.3g},{fit['b']:.6g},{fit['se_b']:.3g},{fit['cov']:.4g},{min(ns)},"
                    f"{max(ns)},{fit['chi2']:.3f},{fit['dof']}\n")
    os.replace(tmp, path)


def read_csv(path):
    """Rows of data/finite_size.csv as dicts of typed values; raises ValueError on a bad file."""
    with open(path) as f:
        lines = [l.rstrip("\n") for l in f if l.strip() and not l.startswith("#")]
    if not lines or lines[0] != HEADER:
        raise ValueError(f"{path}: header is not {HEADER}")
    rows = []
    for line in lines[1:]:
        v = line.split(",")
        if len(v) != len(COLUMNS):
            raise ValueError(f"{path}: {len(v)} fields, expected {len(COLUMNS)}: {line}")
        r = dict(zip(COLUMNS, v))
        for k in COLUMNS:
            if k in ("kick_scheme", "model"):
                continue
            r[k] = int(r[k]) if k in ("n_min", "n_max", "dof") else float(r[k])
            if not math.isfinite(r[k]):
                raise ValueError(f"{path}: {k} = {r[k]} is not finite")
        if r["model"] not in ("1/N", "1/L"):
            raise ValueError(f"{path}: model {r['model']} is not 1/N or 1/L")
        if r["kick_scheme"] not in ("sync", "pairs"):
            raise ValueError(f"{path}: kick_scheme {r['kick_scheme']} is not sync or pairs")
        rows.append(r)
    return rows


def fmt_n(n):
    return "-" if n is None else f"{int(math.ceil(n)):,}"


def read_failures(runs_dir):
    """The runs that failed (OUT/runs/*.failed: the command, rc, and the CLI's error line)."""
    out = []
    for path in sorted(glob.glob(os.path.join(runs_dir, "*.failed"))):
        lines = [l.strip() for l in open(path) if l.strip()]
        words = lines[0].lstrip("# ").split() if lines else []
        opt = {words[i]: words[i + 1] for i in range(len(words) - 1) if words[i].startswith("--")}
        out.append({"e": float(opt.get("--e", "nan")), "nu": float(opt.get("--nu", "nan")),
                    "N": int(opt.get("--particles", 0)), "seed": int(opt.get("--seed", 0)),
                    "error": lines[-1] if lines else ""})
    return out


def write_md(path, result, failures=()):
    out = []
    if failures:
        out.append("Runs that failed (not in the fits):\n")
        out.append("| e | nu | N | seed | error |")
        out.append("|---:|---:|---:|---:|---|")
        for f in sorted(failures, key=lambda f: (f["e"], -f["nu"], f["N"])):
            out.append(f"| {f['e']:g} | {f['nu']:g} | {f['N']:,} | {f['seed']} | {f['error']} |")
        out.append("")
    for p in result:
        e, nu, ref = p["e"], p["nu"], p["ref"]
        out.append(f"### e = {e:g}, nu = {nu:g}\n")
        out.append("| N | L [sigma] | seeds | snapshots | a2 | SE | (a2 - a2_ref) / SE | SE^2 N S | wall [s] | "
                   "collisions/s (wall) |")
        out.append("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for r in p["rows"]:
            d = "ref" if ref is None or r is ref else \
                f"{(r['a2'] - ref['a2']) / math.hypot(r['a2_se'], ref['a2_se']):+.1f}"
            c = r["a2_se"] ** 2 * r["N"] * r["snapshots"]
            seeds = f"{r['seeds']}" if r["seeds"] == 1 else f"{r['seeds']} (chi2 {r['seeds_chi2']:.1f})"
            out.append(f"| {r['N']:,} | {r['L']:.1f} | {seeds} | {r['snapshots']} | {r['a2']:.5f} | "
                       f"{r['a2_se']:.5f} | {d} | {c:.2g} | {r['seconds']:.0f} | "
                       f"{r['collisions'] / r['seconds']:.3g} |")
        out.append("")
        if p["fits"]:
            out.append("| model | a2_inf | SE | slope | SE | slope / SE | cov | chi2 / dof | "
                       "effect at N_min at 2 SE of slope |")
            out.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
            nmin = min(r["N"] for r in p["rows"])
            for m, f in p["fits"].items():
                seen = 2 * f["se_b"] * (x_of(m, nmin, nu) - x_of(m, ref["N"], nu) if ref else x_of(m, nmin, nu))
                out.append(f"| {m}{' (chosen)' if m == p['model'] else ''} | {f['a']:.5f} | {f['se_a']:.5f} | "
                           f"{f['b']:.4g} | {f['se_b']:.3g} | {f['b'] / f['se_b']:+.1f} | {f['cov']:.3g} | "
                           f"{f['chi2']:.2f} / {f['dof']} | {seen:.2g} |")
            out.append("")
            f = p["fits"][p["model"]]
            if abs(f["b"]) < 2 * f["se_b"]:
                out.append(f"Slope not resolved ({p['model']}: {f['b'] / f['se_b']:+.1f} SE): no finite-size "
                           f"effect resolved at this SE; an effect a2(N_min) - a2(ref) of "
                           f"{2 * f['se_b'] * (x_of(p['model'], nmin, nu) - x_of(p['model'], ref['N'], nu) if ref else 0):.2g}"
                           f" would have been seen at 2 SE.")
            else:
                out.append(f"Slope resolved ({p['model']}: {f['b'] / f['se_b']:+.1f} SE).")
        if ref is not None:
            out.append(f"Smallest measured N within 1 SE of the reference box (N = {ref['N']:,}) with every larger "
                       f"N: {fmt_n(p.get('n_data'))}; from the fit: {fmt_n(p.get('n_fit'))}.")
        out.append("")
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        fh.write("\n".join(out) + "\n")
    os.replace(tmp, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", required=True)
    ap.add_argument("--refs", default="0.0429:95495,0.214:477500")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--md", required=True)
    ap.add_argument("--kick-scheme", default="sync")
    ap.add_argument("--kick-ratio", type=float, default=10)
    a = ap.parse_args(argv)
    refs = [(float(s.split(":")[0]), int(s.split(":")[1])) for s in a.refs.split(",") if s]
    files = sorted(glob.glob(os.path.join(a.runs, "*.csv")))
    if not files:
        print(f"finite_size_analysis: no run files in {a.runs}", file=sys.stderr)
        return 1
    runs = [read_run(f) for f in files]
    result = analyse(runs, refs, a.kick_scheme, a.kick_ratio)
    machines = sorted({r["machine"].split(";")[0] for r in runs})
    source = [f"source: scripts/finite-size (granular md --kick-scheme {a.kick_scheme} --kick-ratio "
              f"{a.kick_ratio:g}), {len(runs)} runs; analysis {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC",
              f"machine: {', '.join(machines)}",
              "fit: a2(N) = a2_inf + slope * x(N), x = 1/N or 1/L [1/sigma], weighted least squares on MD a2 +- SE"]
    write_csv(a.csv, result, source)
    write_md(a.md, result, read_failures(a.runs))
    print(open(a.md).read())
    return 0


if __name__ == "__main__":
    sys.exit(main())
