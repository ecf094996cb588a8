#!/usr/bin/python3
"""Aggregates a tools/run_batch output directory into a Table-I-style summary (Python stdlib only).

Reads OUT/.batch/jobs.tsv and each OUT/<variant>/<sequence>/metrics.json; writes OUT/results.md,
OUT/results.csv and OUT/results.json (each atomically). Per row: t %, R deg/m (the paper's figure),
ATE [cm], reference and estimate path lengths [m], real-time factor, with the published figures of
the paper beside ours for sequences whose names match (eval/published_table1.json).
"""

import argparse
import csv
import io
import json
import math
import os
import re
import sys

COLUMNS = [
    ("variant", "variant"), ("sequence", "sequence"), ("status", "status"),
    ("t_pct", "t %"), ("r_deg_per_m", "R deg/m"), ("ate_cm", "ATE cm"),
    ("reference_length_m", "ref length m"), ("estimate_length_m", "est length m"),
    ("realtime_factor", "RT factor"), ("matched_poses", "matched"),
    ("rpe_cm_per_s", "RPE cm/s"),
    ("paper_t_pct", "paper t %"), ("paper_r_deg_per_m", "paper R deg/m"),
    ("paper_gt_length_m", "paper GT length m"), ("paper_length_m", "paper length m"),
]


def get(d, *path):
    for p in path:
        if not isinstance(d, dict) or p not in d:
            return None
        d = d[p]
    return d if isinstance(d, (int, float)) and not isinstance(d, bool) and math.isfinite(d) else None


def match_published(name, published):
    best, best_len = None, 0
    low = name.lower()
    for entry in published.get("sequences", []):
        for alias in entry.get("aliases", [entry["name"]]):
            if re.search(r"(^|[^a-z0-9])" + re.escape(alias.lower()) + r"($|[^a-z0-9])", low) and len(alias) > best_len:
                best, best_len = entry, len(alias)
    return best


def write_atomic(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def fmt(v, digits):
    if v is None:
        return "–"
    if isinstance(v, str):
        return v
    return f"{v:.{digits}f}"


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--output", required=True, help="run_batch output directory")
    ap.add_argument("--published", help="published figures (eval/published_table1.json)")
    args = ap.parse_args(argv)

    published = {}
    if args.published and os.path.exists(args.published):
        with open(args.published) as f:
            published = json.load(f)

    jobs_path = os.path.join(args.output, ".batch", "jobs.tsv")
    rows = []
    with open(jobs_path) as f:
        for line in f:
            fields = line.rstrip("\n").split("\t")
            if len(fields) < 3:
                continue
            variant, name = fields[0], fields[1]
            final = os.path.join(args.output, variant, name)
            row = {"variant": variant, "sequence": name, "status": "pending"}
            metrics_path = os.path.join(final, "metrics.json")
            if os.path.isfile(metrics_path):
                try:
                    with open(metrics_path) as mf:
                        m = json.load(mf)
                    row["status"] = "done"
                except (OSError, ValueError):
                    m = {}
                    row["status"] = "bad metrics.json"
                ev = m.get("evaluation") or {}
                row["t_pct"] = get(ev, "paper", "t_pct")
                row["r_deg_per_m"] = get(ev, "paper", "r_deg_per_m")
                ate = get(ev, "ate", "trans_rmse_m")
                row["ate_cm"] = ate * 100.0 if ate is not None else None
                row["reference_length_m"] = get(ev, "path_length", "reference_m")
                row["estimate_length_m"] = get(ev, "path_length", "estimate_m")
                row["matched_poses"] = get(ev, "matched_poses")
                row["rpe_cm_per_s"] = get(ev, "rpe_1s", "trans_cm_per_s")
                row["realtime_factor"] = get(m, "throughput", "realtime_factor")
                if not ev:
                    row["status"] = "done (no evaluation)"
            elif os.path.isdir(os.path.join(args.output, variant, ".failed", name)):
                row["status"] = "failed"
            pub = match_published(name, published)
            if pub:
                row["paper_t_pct"] = pub.get("t_pct")
                row["paper_r_deg_per_m"] = pub.get("r_deg_per_m")
                row["paper_gt_length_m"] = pub.get("gt_length_m")
                row["paper_length_m"] = pub.get("length_m")
            rows.append({k: row.get(k) for k, _ in COLUMNS})

    digits = {"t_pct": 2, "r_deg_per_m": 3, "ate_cm": 2, "reference_length_m": 2, "estimate_length_m": 2,
              "realtime_factor": 2, "matched_poses": 0, "rpe_cm_per_s": 2, "paper_t_pct": 2,
              "paper_r_deg_per_m": 2, "paper_gt_length_m": 2, "paper_length_m": 2}
    md = ["| " + " | ".join(h for _, h in COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for r in rows:
        md.append("| " + " | ".join(fmt(r[k], digits.get(k, 0)) for k, _ in COLUMNS) + " |")
    note = ("\nt % and R deg/m: mean over the sub-trajectory lengths 10..50 % of the reference path of the RMSE "
            "of trans_perc and rot_deg_per_m (rpg_trajectory_evaluation); paper columns: "
            + published.get("source", "no published figures") + "\n")
    write_atomic(os.path.join(args.output, "results.md"), "\n".join(md) + "\n" + note)

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([k for k, _ in COLUMNS])
    for r in rows:
        w.writerow(["" if r[k] is None else r[k] for k, _ in COLUMNS])
    write_atomic(os.path.join(args.output, "results.csv"), buf.getvalue())
    write_atomic(os.path.join(args.output, "results.json"),
                 json.dumps({"columns": [k for k, _ in COLUMNS], "rows": rows}, indent=2) + "\n")
    done = sum(1 for r in rows if r["status"] and r["status"].startswith("done"))
    print(f"aggregate: {done} of {len(rows)} job(s) done; wrote {os.path.join(args.output, 'results.md')}, .csv, .json")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
