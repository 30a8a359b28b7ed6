"""The density dependence of a2 at e = 0.5: theory, DSMC and MD at small N, in under a minute on
2 cores. Writes density.png (and density.svg) in the current directory.

    PYTHONPATH=build/release/python python3 examples/density.py

The theory and DSMC of the homogeneous gas do not depend on the density (only their time scale
does: docs/physics.md, "Enskog theory"); MD does, and the difference is what mean-field kinetic
theory misses. MD here runs at N = 2000: small boxes, so the numbers carry finite-size effects.
At e = 0.5 such boxes stay homogeneous; at e = 0.1 they undergo inelastic collapse (md/README.md,
"Finite size": N <= 10,000 collapse at nu = 0.214), so the strong-dissipation case needs larger N
than a one-minute example affords. A point whose run fails anyway is marked in the figure with the
reason, not dropped.
"""
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import granular

E = 0.5
NUS = [0.02, 0.05, 0.1, 0.15, 0.214]


def md_point(nu, seed, particles=2000, snapshots=80, interval=3.0, transient=30.0):
    """a2 +- SE over snapshots `interval` collision times apart, after a transient (the CLI's schedule).

    A small box at strong dissipation can undergo inelastic collapse (md/README.md: the engine stops
    when the collision rate runs away); that point then has no MD value, and `failed` says why."""
    try:
        return md_run(nu, seed, particles, snapshots, interval, transient)
    except RuntimeError as err:
        if "inelastic collapse" not in str(err):
            raise
        print(f"nu = {nu}: MD stopped: {err}", file=sys.stderr)
        return {"value": float("nan"), "se": float("nan"), "failed": "inelastic collapse"}


def md_run(nu, seed, particles, snapshots, interval, transient):
    sim = granular.md.Simulation(particles=particles, volume_fraction=nu, restitution=E, forcing=1.0, seed=seed,
                                 check_every_event=False)
    sim.run_collisions(int(transient * particles / 2))
    s = sim.snapshot()
    t0, dt = s["time"], interval / s["collision_frequency"]
    step = granular.md.kick_step(sim)  # snapshots uniform in the kick phase, as the CLI takes them
    sim.snapshot()
    a2 = []
    for k in range(1, snapshots + 1):
        sim.run_until(granular.md.snapshot_time(t0, dt, k, step, seed))
        a2.append(granular.stats.sonine(sim.snapshot()["v"], max_order=2)["a2"])
    return granular.stats.mean_and_se(a2)


def dsmc_point(nu, seed, particles=20000, snapshots=60):
    gas = granular.dsmc.Gas(particles=particles, restitution=E, volume_fraction=nu, seed=seed)
    t0, tau = gas.time, gas.collision_time
    a2 = []
    for k in range(snapshots):
        gas.run_until(t0 + (20 + 3 * k) * tau)
        a2.append(granular.stats.sonine(gas.snapshot(k)["v"], max_order=2)["a2"])
    return granular.stats.mean_and_se(a2)


def main(out="density"):
    start = time.monotonic()
    theory = {K: granular.theory.steady(model="hs", order=K, e=E, nonlinear=True)["a2"] for K in (2, 4)}
    # The engines release the GIL, so two threads use both cores.
    with ThreadPoolExecutor(max_workers=2) as pool:
        md = list(pool.map(lambda a: md_point(*a), [(nu, 10 + i) for i, nu in enumerate(NUS)]))
        dsmc = list(pool.map(lambda a: dsmc_point(*a), [(nu, 20 + i) for i, nu in enumerate(NUS)]))
    print(f"{'nu':>6} {'a2_md':>9} {'se':>7} {'a2_dsmc':>9} {'se':>7}")
    for nu, m, d in zip(NUS, md, dsmc):
        note = f"  MD failed: {m['failed']}" if "failed" in m else ""
        print(f"{nu:6.3f} {m['value']:9.4f} {m['se']:7.4f} {d['value']:9.4f} {d['se']:7.4f}{note}")
    print(f"theory (hs, nonlinear): K = 2: {theory[2]:.4f}, K = 4: {theory[4]:.4f}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5), constrained_layout=True)
    for K, style in ((2, "--"), (4, "-")):
        ax.axhline(theory[K], color="k", ls=style, lw=1, label=f"theory, Sonine K = {K}")
    ax.errorbar(NUS, [d["value"] for d in dsmc], [d["se"] for d in dsmc], fmt="s", ms=4, capsize=2,
                label="DSMC")
    line = ax.errorbar(NUS, [m["value"] for m in md], [m["se"] for m in md], fmt="o", ms=4, capsize=2,
                       label="MD (N = 2000)")
    # A failed MD point is shown where it would be, as a cross with its reason, not left out.
    failed = [(nu, m["failed"]) for nu, m in zip(NUS, md) if "failed" in m]
    if failed:
        at = ax.get_xaxis_transform()  # x in data, y in axes fractions: near the bottom, whatever the data
        ax.plot([nu for nu, _ in failed], [0.08] * len(failed), "x", transform=at, color=line[0].get_color(),
                ms=7, label="MD failed")
        for nu, why in failed:
            ax.annotate(f"failed: {why}", (nu, 0.08), xycoords=at, textcoords="offset points", xytext=(0, 7),
                        ha="center", fontsize=7, color=line[0].get_color())
    ax.set_xlabel(r"volume fraction $\nu$")
    ax.set_ylabel(r"$a_2$")
    ax.set_title(f"e = {E}")
    ax.legend(frameon=False, fontsize=8, loc="best")
    for ext in ("png", "svg"):
        fig.savefig(f"{out}.{ext}", dpi=150)
    print(f"wrote {out}.png and {out}.svg in {time.monotonic() - start:.1f} s")


if __name__ == "__main__":
    main(*sys.argv[1:2])
