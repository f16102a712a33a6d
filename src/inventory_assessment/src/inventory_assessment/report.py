"""Reports of an Assessment: HTML page with embedded PNG plots, CSV exports, the alleged-misses list
to search for by hand, and the robot-vs-handheld figures of merit laid out like Table 5.6.

Plots use matplotlib's object API (Figure, no pyplot state), so no display and no global backend.
"""
from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
import os
from dataclasses import asdict

import numpy as np
from matplotlib.figure import Figure

from inventory_assessment.assessment import Assessment, RoundResult, ZoneAssessment
from inventory_assessment.inputs import HANDHELD, ROBOT
from inventory_assessment.issues import LEFT_OUT, Issue
from inventory_assessment.measures import accuracy_log_model

BASELINE_LABEL = {"raw": "raw (eq. 5.2)", "filtered": "filtered (eq. 5.4)", "verified": "verified (eq. 5.8)",
                  "ground_truth": "ground truth"}
ACC_TARGET = 0.99  # the 99 % line of Figs 5.7 to 5.9
COLORS = {ROBOT: "#1f77b4", HANDHELD: "#ff7f0e"}


# ------------------------------------------------------------------------------------ Table 5.6
TABLE_ROWS = (
    ("acc", "Acc {b} [%]"),
    ("acc_gt", "Acc ground truth [%]"),   # the round's accuracy against the true items, when given (simulation)
    ("duration_s", "ΔT [s]"),
    ("aisles_length_m", "L_aisles [m]"),
    ("distance_m", "d travelled [m]"),
    ("speed_m_s", "v [m/s]"),
    ("effective_speed_m_s", "v_eff [m/s]"),
    ("effective_read_speed", "rs_eff [items/s]"),
)


def _pick_round(rounds, baseline, mode):
    scored = [r for r in rounds if r.accuracy.get(baseline) is not None]
    if not scored:
        return None
    if mode == "best":  # "at its best pass" (§5.2.3): highest accuracy, then the shortest
        return max(scored, key=lambda r: (r.accuracy[baseline], -(r.duration_s or math.inf)))
    return scored


def _mean(values):
    vals = [v for v in values if v is not None]
    return sum(vals) / len(vals) if vals else None


def merit_table(za: ZoneAssessment, mode="best"):
    """{row key: {"robot": value, "handheld": value}} of one zone, Table 5.6's rows; mode "best" takes
    each device's best round, "mean" the mean over its rounds. Accuracy in [0, 1] (the tables print percent)."""
    b = za.baseline_in_use
    out = {k: {} for k, _ in TABLE_ROWS}
    for dev in (ROBOT, HANDHELD):
        picked = _pick_round([r for r in za.rounds if r.device == dev], b, mode)
        if picked is None:
            continue
        rs = [picked] if isinstance(picked, RoundResult) else picked
        out["acc"][dev] = _mean([r.accuracy.get(b) for r in rs])
        out["acc_gt"][dev] = _mean([r.accuracy.get("ground_truth") for r in rs])
        for k in ("duration_s", "distance_m", "speed_m_s", "effective_speed_m_s", "effective_read_speed"):
            out[k][dev] = _mean([getattr(r, k) for r in rs])
        out["aisles_length_m"][dev] = za.aisles_length_m
    return out


def _fmt(key, v):
    if v is None:
        return "–"
    if key in ("acc", "acc_gt"):
        return f"{100 * v:.1f}"
    if key in ("speed_m_s", "effective_speed_m_s"):
        return f"{v:.3f}"
    if key == "duration_s":
        return f"{v:.0f}"
    return f"{v:.1f}"


def _in_unit(key, v):
    """A Table 5.6 value in the unit its label names: accuracies [%] are percent, not fractions."""
    if v is None:
        return None
    return round(100.0 * v, 4) if key in ("acc", "acc_gt") else v


def merit_table_text(za: ZoneAssessment, mode="best"):
    """Table 5.6 as aligned text (the `compare` command)."""
    t = merit_table(za, mode)
    b = za.baseline_in_use
    lines = [f"zone {za.zone} ({mode} round per device; accuracy: {BASELINE_LABEL.get(b, b)})",
             f"{'':22}{'Robot':>10}{'Handheld':>10}"]
    for key, label in TABLE_ROWS:
        if key == "acc_gt" and not t[key]:
            continue   # no ground truth given
        lines.append(f"{label.format(b=b):22}{_fmt(key, t[key].get(ROBOT)):>10}{_fmt(key, t[key].get(HANDHELD)):>10}")
    return "\n".join(lines)


# ------------------------------------------------------------------------------------ plots
def _png(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    return buf.getvalue()


def figure_5_9(a: Assessment):
    """Fig 5.9: zone characteristics (a-c), inventory measures (d-f), figures of merit (g-i); robot and
    handheld as mean bars with min-max ranges."""
    zones = sorted(a.zones)
    fig = Figure(figsize=(12, 10))
    axes = fig.subplots(3, 3)
    layout = (("items_density", "(a) items density [items/m²]"), ("aisles_length_m", "(b) aisles length [m]"),
              ("intricacy", "(c) intricacy [m/m²]"))
    x = list(range(len(zones)))
    for ax, (k, title) in zip(axes[0], layout):
        ax.bar(x, [getattr(a.zones[z], k) or 0 for z in zones], color="#7f7f7f")
        ax.set_title(title, fontsize=10)
        ax.set_xticks(x, zones)
    per_round = (("duration_s", "(d) duration [s]", 1), ("distance_m", "(e) distance [m]", 1),
                 ("speed_m_s", "(f) speed [m/s]", 1), ("acc", "(g) {b} accuracy [%]", 100),
                 ("effective_speed_m_s", "(h) effective speed [m/s]", 1),
                 ("effective_read_speed", "(i) effective read speed [items/s]", 1))
    baseline = next((a.zones[z].baseline_in_use for z in zones), "")
    for ax, (k, title, scale) in zip(axes[1:].ravel(), per_round):
        for j, dev in enumerate((ROBOT, HANDHELD)):
            means, lo, hi = [], [], []
            for z in zones:
                za = a.zones[z]
                vals = [(r.accuracy.get(za.baseline_in_use) if k == "acc" else getattr(r, k))
                        for r in za.rounds if r.device == dev]
                vals = [v * scale for v in vals if v is not None]
                m = sum(vals) / len(vals) if vals else 0.0
                means.append(m)
                lo.append(m - min(vals) if vals else 0.0)
                hi.append(max(vals) - m if vals else 0.0)
            xs = [i + (j - 0.5) * 0.38 for i in x]
            ax.bar(xs, means, width=0.38, color=COLORS[dev], label=dev, yerr=[lo, hi], capsize=3)
        if k == "acc":
            ax.axhline(100 * ACC_TARGET, color="red", linestyle="--", linewidth=1)
            tops = [r.accuracy.get(a.zones[z].baseline_in_use) for z in zones for r in a.zones[z].rounds]
            low = min([t for t in tops if t is not None] or [0.9])
            ax.set_ylim(max(0.0, 100 * low - 2), 100.5)
        ax.set_title(title.format(b=baseline), fontsize=10)
        ax.set_xticks(x, zones)
    axes[1][0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def figure_accuracy_over_time(za: ZoneAssessment):
    """Fig 5.4: accuracy over time of each round with read stamps, with eq. 5.15's log model."""
    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
    drawn = False
    styles = ("-", "--", "-.", (0, (1, 1)))
    per_device = {}
    for r in za.rounds:
        if len(r.curve_t_s) > 1:
            k = per_device[r.device] = per_device.get(r.device, -1) + 1
            ax.step(r.curve_t_s, [100 * v for v in r.curve_acc], where="post", color=COLORS[r.device], alpha=0.8,
                    linestyle=styles[k % len(styles)], label=f"{r.device} {r.name}")
            drawn = True
            if r.t100_s and r.device == ROBOT:
                t = np.linspace(0, r.curve_t_s[-1], 100)
                ax.plot(t, 100 * accuracy_log_model(t, r.t100_s), ":", color="gray", linewidth=1,
                        label=f"log2(t/t100+1), t100={r.t100_s:.0f} s (eq. 5.15)")
    ax.axhline(100 * ACC_TARGET, color="red", linestyle="--", linewidth=1)
    ax.set_xlabel("time since the start of the round [s]")
    ax.set_ylabel(f"{za.baseline_in_use} accuracy [%]")
    ax.set_title(f"zone {za.zone}: accuracy over time (Fig 5.4)", fontsize=10)
    if drawn:
        ax.legend(fontsize=7, loc="lower right")
    else:
        ax.text(0.5, 0.5, "no read stamps in this zone's rounds", ha="center", transform=ax.transAxes)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------------ CSV / JSON
ROUND_FIELDS = ("zone", "device", "name", "size", "in_zone", "duration_s", "distance_m", "acc_raw", "acc_filtered",
                "acc_verified", "acc_ground_truth", "speed_m_s", "effective_speed_m_s", "effective_read_speed",
                "t100_s", "source")
ZONE_FIELDS = ("zone", "baseline_in_use", "n_robot_rounds", "n_handheld_rounds", "B_raw", "B_filtered", "B_verified",
               "ground_truth", "product_types", "perpetual_items", "alleged_misses", "verified_misses", "surplus",
               "area_m2", "aisles_length_m", "intricacy", "items_density", "lineal_density", "out_of_zone", "not_gs1")


def round_rows(a: Assessment):
    for z in sorted(a.zones):
        for r in a.zones[z].rounds:
            row = {k: getattr(r, k, None) for k in ROUND_FIELDS}
            for b in ("raw", "filtered", "verified", "ground_truth"):
                row[f"acc_{b}"] = r.accuracy.get(b)
            yield row


def zone_rows(a: Assessment):
    for z in sorted(a.zones):
        za = a.zones[z]
        row = {k: getattr(za, k, None) for k in ZONE_FIELDS}
        row.update({"B_raw": za.sizes.get("raw"), "B_filtered": za.sizes.get("filtered"),
                    "B_verified": za.sizes.get("verified"), "ground_truth": za.sizes.get("ground_truth"),
                    "alleged_misses": sum(za.alleged_misses.values()), "verified_misses": len(za.verified_misses),
                    "surplus": sum(za.surplus.values())})
        yield row


def alleged_miss_rows(a: Assessment):
    """One row per alleged missing item (eq. 5.5), with empty found/readable/epc columns to fill in by
    hand; the filled file is the --verification input (eq. 5.6)."""
    for z in sorted(a.zones):
        za = a.zones[z]
        for sku in sorted(za.alleged_misses):
            for k in range(1, za.alleged_misses[sku] + 1):
                yield {"zone": z, "sku": sku, "item": k, "alleged_missing": za.alleged_misses[sku],
                       "found": "", "readable": "", "epc": ""}


def _write_csv(path, fields, rows):
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(fields))
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in fields})


def assessment_to_dict(a: Assessment):
    d = asdict(a)
    d["issues"] = [i.as_dict() if isinstance(i, Issue) else i for i in a.issues]
    return d


def assessment_from_dict(d):
    zones = {}
    for z, zd in d["zones"].items():
        rounds = [RoundResult(**r) for r in zd.pop("rounds")]
        zones[z] = ZoneAssessment(**zd, rounds=rounds)
    return Assessment(zones, [Issue(**i) for i in d["issues"]], d["baseline_choice"], d.get("inputs", {}),
                      d.get("not_gs1_examples", []))


# ------------------------------------------------------------------------------------ HTML
CSS = """body{font-family:sans-serif;margin:2em;max-width:1200px}table{border-collapse:collapse;margin:1em 0}
td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eee}td.l,th.l{text-align:left}
.warn{color:#a40}.note{color:#555;font-size:90%}h2{border-bottom:1px solid #ccc}"""


def _table(header, rows, left=1):
    out = ["<table><tr>" + "".join(f"<th class='{'l' if i < left else ''}'>{html.escape(str(h))}</th>"
                                   for i, h in enumerate(header)) + "</tr>"]
    for row in rows:
        out.append("<tr>" + "".join(f"<td class='{'l' if i < left else ''}'>{html.escape(str(c))}</td>"
                                    for i, c in enumerate(row)) + "</tr>")
    return "\n".join(out) + "</table>"


def _v(v, digits=3):
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def _pct(v):
    return "–" if v is None else f"{100 * v:.2f}"


def _img(png, alt):
    return f"<img alt='{html.escape(alt)}' src='data:image/png;base64,{base64.b64encode(png).decode()}'>"


def render_html(a: Assessment, pngs, title="Inventory assessment", mode="best", max_misses=200):
    """The report page; `pngs` maps a name ('fig5_9', 'time_<zone>') to PNG bytes, embedded inline."""
    zones = sorted(a.zones)
    p = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
         f"<style>{CSS}</style></head><body><h1>{html.escape(title)}</h1>"]
    if a.inputs:
        p.append("<h2>Inputs</h2>" + _table(["data set", "given"], [[k, v] for k, v in a.inputs.items()]))
    have = {k: bool(a.inputs.get(k)) for k in ("robot", "handheld", "zones", "perpetual", "verification")}
    p.append("<h2>Accuracy measures available (Table 5.1)</h2>" + _table(
        ["measure", "R", "H", "Z", "P + verification", "computed"],
        [["raw accuracy", "x", "x", "", "", "yes" if have["robot"] or have["handheld"] else "no"],
         ["filtered accuracy", "x", "x", "x", "", "yes" if have["zones"] else "no (no zones file)"],
         ["verified accuracy", "x", "x", "x", "x",
          "yes" if have["zones"] and have["perpetual"] and have["verification"] else
          "no (needs the zones, perpetual inventory and verification files)"]]))
    p.append("<h2>Zones</h2>" + _table(
        ["zone", "baseline in use", "robot rounds", "handheld rounds", "|B_raw|", "|B_filtered|", "|B_verified|",
         "|ground truth|", "|Z|", "Σ P_z", "alleged misses M̂", "verified misses M", "surplus over P",
         "out of zone", "not GS1", "A [m²]", "L_aisles [m]", "intricacy [m/m²]", "σ [items/m²]", "λ [items/m]"],
        [[r["zone"], r["baseline_in_use"], r["n_robot_rounds"], r["n_handheld_rounds"], _v(r["B_raw"]),
          _v(r["B_filtered"]), _v(r["B_verified"]), _v(r["ground_truth"]), _v(r["product_types"]),
          _v(r["perpetual_items"]), r["alleged_misses"], r["verified_misses"], r["surplus"], r["out_of_zone"],
          r["not_gs1"], _v(r["area_m2"], 1), _v(r["aisles_length_m"], 1), _v(r["intricacy"], 2),
          _v(r["items_density"], 1), _v(r["lineal_density"], 1)] for r in zone_rows(a)]))
    p.append("<p class='note'>Baseline growth as rounds are added (eq. 5.3: add rounds until the increment is "
             "residual): " + "; ".join(f"{z}: {' → '.join(map(str, a.zones[z].baseline_growth))}" for z in zones)
             + "</p>")
    for z in zones:
        za = a.zones[z]
        t = merit_table(za, mode)
        b = za.baseline_in_use
        p.append(f"<h2>Zone {html.escape(z)}: robot vs handheld (laid out like Table 5.6)</h2>")
        p.append(_table(["", "Robot", "Handheld"],
                        [[label.format(b=b), _fmt(k, t[k].get(ROBOT)), _fmt(k, t[k].get(HANDHELD))]
                         for k, label in TABLE_ROWS if k != "acc_gt" or t[k]]))
        p.append(f"<p class='note'>{mode} round of each device; v = d/ΔT; v_eff = L_aisles/ΔT·(2^Acc−1) "
                 "(eq. 5.18); rs_eff = identified items of the zone per second (eq. 5.19). The thesis' Table 5.6 "
                 "labels the travelled distance 'L_aisles'; here both are shown.</p>")
        p.append(_table(["device", "round", "|I|", "|I ⊂ Z|", "ΔT [s]", "d [m]", "Acc raw %", "Acc filtered %",
                         "Acc verified %", "Acc ground truth %", "v [m/s]", "v_eff [m/s]", "rs_eff [items/s]",
                         "t100 [s]"],
                        [[r.device, r.name, r.size, _v(r.in_zone), _v(r.duration_s, 0), _v(r.distance_m, 1),
                          _pct(r.accuracy.get("raw")), _pct(r.accuracy.get("filtered")),
                          _pct(r.accuracy.get("verified")), _pct(r.accuracy.get("ground_truth")),
                          _v(r.speed_m_s), _v(r.effective_speed_m_s), _v(r.effective_read_speed, 1),
                          _v(r.t100_s, 0)] for r in za.rounds], left=2))
        if f"time_{z}" in pngs:
            p.append(_img(pngs[f"time_{z}"], f"accuracy over time, zone {z}"))
        if za.alleged_misses:
            items = sorted(za.alleged_misses.items(), key=lambda kv: -kv[1])
            p.append(f"<h3>Alleged misses M̂ to search for by hand (eq. 5.5): {sum(za.alleged_misses.values())} "
                     f"items of {len(items)} SKUs</h3>")
            p.append(_table(["SKU", "alleged missing"], items[:max_misses]))
            if len(items) > max_misses:
                p.append(f"<p class='note'>{len(items) - max_misses} more SKUs in alleged_misses.csv.</p>")
        if za.surplus:
            p.append(f"<p class='note'>{sum(za.surplus.values())} items of {len(za.surplus)} SKUs were identified "
                     "beyond the perpetual inventory's quantity: the record is low there (RFID has no false "
                     "positives, §5.1.1).</p>")
        if za.verification_given:
            p.append(f"<p>Verification (eq. 5.6): {len(za.verified_misses)} of {sum(za.alleged_misses.values())} "
                     "alleged misses were found and readable; B_verified = B_filtered ∪ M (eq. 5.7).</p>")
    if "fig5_9" in pngs:
        p.append("<h2>Summary per zone (like Fig 5.9)</h2>" + _img(pngs["fig5_9"], "figure 5.9"))
    if a.not_gs1_examples or any(a.zones[z].not_gs1 for z in zones):
        n = sum(a.zones[z].not_gs1 for z in zones)
        p.append(f"<h2>EPCs that are not GS1 codes</h2><p>{n} EPCs could not be decoded to a GS1 scheme; each is "
                 "kept and counted under its own code (so it matches a zone only if the zones file lists that code). "
                 f"Examples: {html.escape(', '.join(a.not_gs1_examples))}</p>")
    left = [i for i in a.issues if i.action == LEFT_OUT]
    p.append(f"<h2>What was left out ({len(left)} rows or files) and other notes ({len(a.issues) - len(left)})</h2>")
    if a.issues:
        p.append(_table(["file", "line", "column", "problem", "action"],
                        [[i.file, _v(i.line), _v(i.column), i.message, i.action] for i in a.issues], left=5))
    else:
        p.append("<p>Nothing: every row of every input was used.</p>")
    p.append("</body></html>")
    return "\n".join(p)


def write_report(a: Assessment, out_dir, title="Inventory assessment", mode="best", plots=True):
    """Write report.html (plots embedded), the PNGs, rounds.csv, zones.csv, table_5_6.csv,
    alleged_misses.csv and assessment.json into `out_dir`; returns {name: path}. plots=False skips the
    PNGs (the slow part on large batches)."""
    os.makedirs(out_dir, exist_ok=True)
    pngs = {}
    if a.zones and plots:
        pngs["fig5_9"] = _png(figure_5_9(a))
        for z in a.zones:
            pngs[f"time_{z}"] = _png(figure_accuracy_over_time(a.zones[z]))
    paths = {}
    for name, data in pngs.items():
        paths[name] = os.path.join(out_dir, f"{name}.png")
        with open(paths[name], "wb") as f:
            f.write(data)
    paths["html"] = os.path.join(out_dir, "report.html")
    with open(paths["html"], "w", encoding="utf-8") as f:
        f.write(render_html(a, pngs, title, mode))
    paths["rounds"] = os.path.join(out_dir, "rounds.csv")
    _write_csv(paths["rounds"], ROUND_FIELDS, round_rows(a))
    paths["zones"] = os.path.join(out_dir, "zones.csv")
    _write_csv(paths["zones"], ZONE_FIELDS, zone_rows(a))
    paths["alleged_misses"] = os.path.join(out_dir, "alleged_misses.csv")
    _write_csv(paths["alleged_misses"], ("zone", "sku", "item", "alleged_missing", "found", "readable", "epc"),
               alleged_miss_rows(a))
    paths["table_5_6"] = os.path.join(out_dir, "table_5_6.csv")
    rows = []
    for z in sorted(a.zones):
        t = merit_table(a.zones[z], mode)
        for k, label in TABLE_ROWS:
            if k == "acc_gt" and not t[k]:
                continue   # no ground truth given
            rows.append({"zone": z, "measure": label.format(b=a.zones[z].baseline_in_use),
                         "robot": _in_unit(k, t[k].get(ROBOT)), "handheld": _in_unit(k, t[k].get(HANDHELD))})
    _write_csv(paths["table_5_6"], ("zone", "measure", "robot", "handheld"), rows)
    paths["json"] = os.path.join(out_dir, "assessment.json")
    with open(paths["json"], "w", encoding="utf-8") as f:
        json.dump(assessment_to_dict(a), f, indent=1, default=str)
    paths["issues"] = os.path.join(out_dir, "issues.txt")
    with open(paths["issues"], "w", encoding="utf-8") as f:
        f.writelines(f"{i}\n" for i in a.issues)
    return paths
