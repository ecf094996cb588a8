#!/usr/bin/python3
"""Plots of an esvo evaluation (Debian's python3-numpy and python3-matplotlib only, Agg backend).

Writes three PNGs named after the sequence into --output:
  <name>_xyz.png       x, y, z against time for the estimate and the reference (the paper's Fig. 3)
  <name>_topview.png   top view x-y of both trajectories (the paper's Fig. 4)
  <name>_relative.png  relative error against sub-trajectory length (needs --metrics; per-sample
                       boxplots when the metrics were written with `esvo-cli eval --samples`)

The estimate is drawn aligned: from --aligned (esvo-cli eval --aligned-output), else by applying the
alignment_transform of --metrics to --estimate, else as is (stated in the title).

  python3 eval/plot_trajectory.py --estimate E.tum --reference R.tum [--aligned A.tum]
          [--metrics metrics.json] --output DIR --name SEQ
"""

import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_tum(path):
    """Returns (t [s], positions Nx3) of a TUM file (t tx ty tz qx qy qz qw; '#' comments)."""
    rows = []
    with open(path) as f:
        for line_no, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            fields = line.replace(",", " ").split()
            if len(fields) != 8:
                raise ValueError(f"{path}:{line_no}: expected 8 columns, found {len(fields)}")
            rows.append([float(v) for v in fields[:4]])
    if not rows:
        raise ValueError(f"{path}: no poses")
    a = np.array(rows)
    return a[:, 0], a[:, 1:4]


def evaluation_of(metrics):
    return metrics.get("evaluation", metrics) if metrics else None


def aligned_estimate(args, metrics):
    if args.aligned:
        t, p = read_tum(args.aligned)
        return t, p, "aligned estimate"
    t, p = read_tum(args.estimate)
    ev = evaluation_of(metrics)
    if ev and "alignment_transform" in ev:
        tr = ev["alignment_transform"]
        R = np.array(tr["R_ref_est"], dtype=float).reshape(3, 3)
        s = float(tr["scale"])
        t_vec = np.array(tr["t_ref_est"], dtype=float)
        return t, s * p @ R.T + t_vec, f"estimate ({ev.get('alignment', '?')}-aligned)"
    return t, p, "estimate (not aligned)"


def plot_xyz(path, name, t_ref, p_ref, t_est, p_est, est_label):
    t0 = min(t_ref[0], t_est[0])
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True)
    for k, (ax, axis) in enumerate(zip(axes, "xyz")):
        ax.plot(t_ref - t0, p_ref[:, k], color="black", lw=1.6, label="reference")
        ax.plot(t_est - t0, p_est[:, k], color="tab:red", lw=1.2, ls="--", label=est_label)
        ax.set_ylabel(f"{axis} [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=9)
    axes[-1].set_xlabel(f"time [s] since {t0:.3f}")
    fig.suptitle(f"{name}: position against time")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_topview(path, name, p_ref, p_est, est_label):
    fig, ax = plt.subplots(figsize=(7.5, 7.5))
    ax.plot(p_ref[:, 0], p_ref[:, 1], color="black", lw=1.6, label="reference")
    ax.plot(p_est[:, 0], p_est[:, 1], color="tab:red", lw=1.2, ls="--", label=est_label)
    ax.plot(p_ref[0, 0], p_ref[0, 1], "o", color="black", ms=6, label="reference start")
    ax.plot(p_est[0, 0], p_est[0, 1], "s", color="tab:red", ms=5, label="estimate start")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=9)
    ax.set_title(f"{name}: top view")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_relative(path, name, ev):
    per = [p for p in ev["relative"]["per_length"]]
    lengths = [p["length_m"] for p in per]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, key, label in ((axes[0], "trans_perc", "translation error [%]"),
                           (axes[1], "rot_deg_per_m", "rotation error [deg/m]")):
        positions = np.arange(len(per))
        samples = [p.get("samples", {}).get(key) for p in per]
        if all(s is not None for s in samples) and any(len(s) for s in samples):
            data = [np.array([v for v in s if v is not None], dtype=float) for s in samples]
            ax.boxplot([d if len(d) else [np.nan] for d in data], positions=positions, widths=0.5,
                       showfliers=False)
        else:
            med = np.array([p[key]["median"] if p["num_samples"] else np.nan for p in per], dtype=float)
            lo = np.array([p[key]["min"] if p["num_samples"] else np.nan for p in per], dtype=float)
            hi = np.array([p[key]["max"] if p["num_samples"] else np.nan for p in per], dtype=float)
            ax.errorbar(positions, med, yerr=[med - lo, hi - med], fmt="o", color="tab:blue", capsize=4,
                        label="median (min..max)")
        rmse = np.array([p[key]["rmse"] if p["num_samples"] else np.nan for p in per], dtype=float)
        ax.plot(positions, rmse, "D", color="tab:red", label="RMSE")
        ax.set_xticks(positions)
        ax.set_xticklabels([f"{L:.2f}\n(n={p['num_samples']})" for L, p in zip(lengths, per)], fontsize=8)
        ax.set_xlabel("sub-trajectory length [m]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    paper = ev.get("paper", {})
    t_pct, r = paper.get("t_pct"), paper.get("r_deg_per_m")
    summary = ""
    if t_pct is not None and r is not None:
        summary = f"  (mean RMSE: t {t_pct:.2f} %, R {r:.3f} deg/m over {paper.get('lengths_used')} lengths)"
    fig.suptitle(f"{name}: relative error{summary}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--estimate", required=True, help="estimated trajectory (TUM)")
    ap.add_argument("--reference", required=True, help="reference trajectory (TUM)")
    ap.add_argument("--aligned", help="aligned estimate (TUM, from esvo-cli eval --aligned-output)")
    ap.add_argument("--metrics", help="metrics.json of esvo-cli eval/run (alignment, relative errors)")
    ap.add_argument("--output", required=True, help="output directory")
    ap.add_argument("--name", required=True, help="sequence name (PNG file prefix and titles)")
    args = ap.parse_args(argv)

    try:
        metrics = None
        if args.metrics:
            with open(args.metrics) as f:
                metrics = json.load(f)
        t_ref, p_ref = read_tum(args.reference)
        t_est, p_est, est_label = aligned_estimate(args, metrics)
    except (OSError, ValueError, KeyError) as e:
        print(f"plot_trajectory.py: {e}", file=sys.stderr)
        return 3
    os.makedirs(args.output, exist_ok=True)
    written = []
    p = os.path.join(args.output, f"{args.name}_xyz.png")
    plot_xyz(p, args.name, t_ref, p_ref, t_est, p_est, est_label)
    written.append(p)
    p = os.path.join(args.output, f"{args.name}_topview.png")
    plot_topview(p, args.name, p_ref, p_est, est_label)
    written.append(p)
    ev = evaluation_of(metrics)
    if ev and "relative" in ev:
        p = os.path.join(args.output, f"{args.name}_relative.png")
        plot_relative(p, args.name, ev)
        written.append(p)
    for p in written:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
