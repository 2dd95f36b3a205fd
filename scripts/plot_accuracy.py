#!/usr/bin/env python3
"""The accuracy-cost map: error against wall time per simulated second, from the CSV that
build/bench/wetdem_accuracy_map prints.

  build/bench/wetdem_accuracy_map > accuracy.csv
  /usr/bin/python3 scripts/plot_accuracy.py accuracy.csv docs/figures/accuracy_cost.png \
      [wedge.csv docs/figures/accuracy_wedge.png]

One panel per error metric; each point is a time step (labelled t_c/n), double and float apart.
With the CSV of build/bench/wetdem_wedge_accuracy also the wedge's figure: the error of <V_b>
against cost for each dt, with the seed-to-seed noise band, and the open model choices.
Prints the tables docs/accuracy.md shows (markdown).
"""
import csv
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("plot_accuracy.py needs matplotlib: apt-get install python3-matplotlib")

TITLES = {
    "restitution": "restitution e (relative error)",
    "duration": "contact duration (relative error)",
    "energy_drift": "energy drift, undamped bed, 0.2 s",
    "rupture": "rupture distance: (gap - S_c) / S_c",
    "rupture_work": "work to rupture, force cut at S_c",
    "rupture_work_taper": "work to rupture, taper 0.05",
}


def main():
    if len(sys.argv) not in (3, 5):
        sys.exit(__doc__)
    rows = list(csv.DictReader(open(sys.argv[1])))
    dt_rows = [r for r in rows if r["choice"] == "dt"]
    fig, axes = plt.subplots(3, 2, figsize=(10, 10))
    for ax, metric in zip(axes.flat, TITLES):
        for scalar, marker in (("double", "o"), ("float", "s")):
            pts = [r for r in dt_rows if r["metric"] == metric and r["scalar"] == scalar]
            x = [float(r["cost_s_per_sim_s"]) for r in pts]
            y = [max(abs(float(r["error"])), 1e-17) for r in pts]
            ax.loglog(x, y, marker + "-", label=scalar)
            for xi, yi, r in zip(x, y, pts):
                if scalar == "double":
                    ax.annotate(r["value"], (xi, yi), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.set_title(TITLES[metric], fontsize=9)
        ax.set_xlabel("wall s per simulated s (2,000 wet spheres, one core)")
        ax.set_ylabel("error")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=130)

    values = []
    for r in dt_rows:
        if r["value"] not in values:
            values.append(r["value"])
    print("| dt | scalar | cost [s per simulated s] | restitution | duration | energy drift | rupture "
          "| rupture work, cut | rupture work, taper 0.05 |")
    print("|---|---|---|---|---|---|---|---|---|")
    for scalar in ("double", "float"):
        for v in values:
            sel = {r["metric"]: r for r in dt_rows if r["value"] == v and r["scalar"] == scalar}
            if not sel:
                continue
            cost = float(next(iter(sel.values()))["cost_s_per_sim_s"])
            cells = [f"{float(sel[m]['error']):.2e}" if m in sel else "-" for m in TITLES]
            print(f"| {v} | {scalar} | {cost:.2f} | " + " | ".join(cells) + " |")
    skin = [r for r in rows if r["choice"] == "skin"]
    if skin:
        print()
        print("| skin | cost [s per simulated s] |")
        print("|---|---|")
        for r in skin:
            print(f"| {r['value']} | {float(r['cost_s_per_sim_s']):.2f} |")
    if len(sys.argv) == 5:
        wedge(sys.argv[3], sys.argv[4])


def wedge(csv_path, png):
    rows = list(csv.DictReader(open(csv_path)))
    runs = [r for r in rows if r["seed"] != "mean"]
    means = {(r["choice"], r["value"]): r for r in rows if r["seed"] == "mean"}
    ref = means[("reference", "t_c/400")]
    ref_vb = float(ref["mean_vb_nl"])
    # Noise of one run: dt does not change <V_b> measurably here, so the scatter of a seed's
    # runs over the time steps (reference included) about their mean is run-to-run noise (the
    # chaos of the flow). A difference of two 3-seed means has sqrt(2/3) of it.
    same_model = [r for r in runs if r["choice"] in ("dt", "reference")]
    resid, groups = [], 0
    for seed in sorted({r["seed"] for r in same_model}):
        v = [float(r["mean_vb_nl"]) for r in same_model if r["seed"] == seed]
        m = sum(v) / len(v)
        resid += [x - m for x in v]
        groups += 1
    sd_run = (sum(x * x for x in resid) / (len(resid) - groups)) ** 0.5 / ref_vb
    noise = (2 / 3) ** 0.5 * sd_run
    dts = [r for (c, _), r in means.items() if c == "dt"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    x = [float(r["cost_s_per_sim_s"]) for r in dts]
    y = [float(r["error"]) * 100 for r in dts]
    a.semilogx(x, y, "o-")
    for xi, yi, r in zip(x, y, dts):
        a.annotate(r["value"], (xi, yi), fontsize=7, xytext=(3, 3), textcoords="offset points")
    a.axhspan(-noise * 100, noise * 100, color="0.85", label="noise of the difference (1 sd)")
    a.axhline(0, color="k", lw=0.5)
    a.set_xlabel("wall s per simulated s of shear (small wedge, one core)")
    a.set_ylabel("<V_b> against t_c/400 [%] (mean of 3 seeds)")
    a.legend(fontsize=7)
    a.set_title("time step", fontsize=9)
    base = float(means[("dt", "t_c/50")]["mean_vb_nl"])
    ch = [r for (c, _), r in means.items() if c not in ("dt", "reference")]
    change = [(float(r["mean_vb_nl"]) / base - 1) * 100 for r in ch]
    b.axvspan(-noise * 100, noise * 100, color="0.85", zorder=0)
    b.barh([f"{r['choice']}={r['value']}" for r in ch], change, zorder=3)
    b.axvline(0, color="k", lw=0.5)
    b.set_xlabel("<V_b> against the default at t_c/50 [%] (3 seeds)")
    b.set_title("open model choices", fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=130)
    print()
    print(f"reference <V_b> = {ref_vb:.2f} nl; one run's noise {sd_run * 100:.1f} %, "
          f"of a difference of 3-seed means {noise * 100:.1f} %")
    print()
    print("| setting | <V_b> [nl] | against t_c/400 | against default, t_c/50 "
          "| wet contacts per particle | cost [s per simulated s] |")
    print("|---|---|---|---|---|---|")
    for (c, v), r in means.items():
        vb = float(r["mean_vb_nl"])
        against_base = "-" if c in ("dt", "reference") else f"{(vb / base - 1) * 100:+.1f} %"
        print(f"| {c} {v} | {vb:.2f} | {(vb / ref_vb - 1) * 100:+.1f} % | {against_base} | "
              f"{float(r['wet_per_particle']):.2f} | {float(r['cost_s_per_sim_s']):.1f} |")


if __name__ == "__main__":
    main()
