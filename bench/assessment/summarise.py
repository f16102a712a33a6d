#!/usr/bin/env python3
"""Markdown summary of a store_zones assessment run (for the package docs): the zones table, the per-round
accuracies and the Table 5.6 comparison per zone. Usage: summarise.py OUT_DIR (of store_zones.py)."""
import json
import os
import sys

from inventory_assessment.report import BASELINE_LABEL, TABLE_ROWS, _fmt, assessment_from_dict, merit_table


def pct(v):
    return "–" if v is None else f"{100 * v:.2f}"


def main(out_dir):
    with open(os.path.join(out_dir, "assessment.json")) as f:
        a = assessment_from_dict(json.load(f))
    with open(os.path.join(out_dir, "meta.json")) as f:
        meta = json.load(f)
    lines = [f"Produced by: **{meta['model']}** (seed {meta['seed']}, {meta['wall_s']:.0f} s wall).", ""]
    lines += ["| zone | robot path | \\|B_raw\\| | \\|B_filtered\\| | \\|B_verified\\| | ground truth | M̂ | M | "
              "A [m²] | L [m] | intricacy | σ [items/m²] | λ [items/m] |", "|" + "---|" * 13]
    for z, za in sorted(a.zones.items()):
        path = "aisles" if meta["timing"][z]["aisles_entered"] else "end corridors"
        lines.append(f"| {z} | {path} | {za.sizes.get('raw')} | {za.sizes.get('filtered')} | "
                     f"{za.sizes.get('verified')} | {za.sizes.get('ground_truth')} | "
                     f"{sum(za.alleged_misses.values())} | {len(za.verified_misses)} | {za.area_m2:.0f} | "
                     f"{za.aisles_length_m:.0f} | {za.intricacy:.2f} | {za.items_density:.1f} | "
                     f"{za.lineal_density:.1f} |")
    lines += ["", "| zone | device | round | \\|I\\| | ΔT [s] | d [m] | raw % | filtered % | verified % | "
              "ground truth % | v_eff [m/s] | rs_eff [items/s] |", "|" + "---|" * 12]
    for z, za in sorted(a.zones.items()):
        for r in za.rounds:
            lines.append(f"| {z} | {r.device} | {r.name} | {r.size} | {r.duration_s:.0f} | {r.distance_m:.0f} | "
                         f"{pct(r.accuracy.get('raw'))} | {pct(r.accuracy.get('filtered'))} | "
                         f"{pct(r.accuracy.get('verified'))} | {pct(r.accuracy.get('ground_truth'))} | "
                         f"{r.effective_speed_m_s:.3f} | {r.effective_read_speed:.1f} |")
    for z, za in sorted(a.zones.items()):
        t = merit_table(za, "best")
        lines += ["", f"Table 5.6 layout, {z} (best round per device; accuracy {BASELINE_LABEL[za.baseline_in_use]}):",
                  "", "| | Robot | Handheld |", "|---|---|---|"]
        for k, label in TABLE_ROWS:
            lines.append(f"| {label.format(b=za.baseline_in_use)} | {_fmt(k, t[k].get('robot'))} | "
                         f"{_fmt(k, t[k].get('handheld'))} |")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
