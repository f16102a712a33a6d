#!/usr/bin/env python3
"""Joint fit of the RFID model's free parameters against thesis Table 5.4's means (issue 20, item 1).

Targets: the six independent means of Table 5.4 that the calibration scenario reproduces, configurations
A, B, C after passes 1 and 2 (86.2, 96.4, 97.3, 98.9, 99.2, 99.6 %). Passes 3 and 4 are not targets: they
add under a point and the thesis calls them negligible. Fitted: at most as many values as there are
targets; by default the four that no datasheet or measurement fixes (docs/rfid_model.md, "Parameters"):

  material_detuning_db.books  the loss of a label between a book's pages (detuning + absorption) [dB]
  fading_k_factor_db          Rice K between the packed shelves [dB]
  fading_doppler_hz           drift rate of the scattered waves (people, the mast settling) [Hz]
  detuning_spread_db          mean of the per-tag exponential extra detuning [dB]

Procedure (coarse on purpose: each evaluation drives A, B and C over every seed, about a minute of CPU per
seed). The calibration scenario is rfid_scenarios.calibration_run: library_aisle, two passes, the node's own
control and twist (rfid_driven_nav's NavControl, TwistGenerator and config yaml), fixed seeds (common random
numbers: every point sees the same worlds' radio and path errors, so differences are not seed noise).
1. Evaluate the start point (the current defaults, or --start) and, for each fitted parameter, the start
   point moved by its step: a forward-difference Jacobian J[target, parameter] = d accuracy / d parameter
   [points per unit], which is also the reported sensitivity.
2. A Gauss-Newton step on the residuals r = model − thesis: minimise |r + J·Δ|² within the parameters'
   bounds (scipy.optimize.lsq_linear), Δ limited to --max-step steps per parameter (a trust region: the
   accuracies saturate near 100 %, the linearisation holds for small moves only).
3. Evaluate the new point; keep it when the residuals' norm fell, else halve Δ once more (a line search of
   --halvings evaluations). Repeat from 1 for --iterations.
Prints per target: thesis, start, fit, residual; per parameter: start, fit, sensitivity per target; writes
JSON (out/bench/calibrate_rfid.json) and the same as a markdown table next to it (calibrate_rfid.md; remade
from a JSON alone with --table-from). The fit is not applied: change RfidConfig's defaults by hand, then
re-measure (bench/sim_rfid.py) and update the guard's bands (test_rfid_calibration.py).

    tools/run python bench/calibrate_rfid.py [--seeds 1,2] [--iterations 1] [--jobs 2] [--start k=v ...]
    tools/run python bench/calibrate_rfid.py --table-from out/bench/calibrate_rfid.json
"""
import argparse
import datetime
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from scipy.optimize import lsq_linear

from advanrobot_sim.rfid_model import RfidConfig
from advanrobot_sim.rfid_scenarios import THESIS_TABLE_5_4, calibration_run

TARGETS = [(c, p) for c in ("A", "B", "C") for p in (1, 2)]   # (configuration, pass)
#: name -> (step for the Jacobian, lower bound, upper bound); "a.b" is key b of the mapping parameter a
PARAMETERS = {
    "material_detuning_db.books": (1.0, 8.0, 26.0),
    "fading_k_factor_db": (1.5, -12.0, 6.0),
    "fading_doppler_hz": (0.03, 0.0, 0.3),
    "detuning_spread_db": (0.5, 0.0, 4.0),
}


def get_value(cfg, name):
    key, _, sub = name.partition(".")
    value = getattr(cfg, key)
    return float(value[sub]) if sub else float(value)


def overrides_of(point):
    """RfidConfig.from_dict overrides for a {name: value} point."""
    out = {}
    for name, value in point.items():
        key, _, sub = name.partition(".")
        if sub:
            out.setdefault(key, {})[sub] = float(value)
        else:
            out[key] = float(value)
    return out


def _job(args):
    configuration, seed, overrides = args
    run = calibration_run(configuration, seed, passes=2, overrides=overrides)
    return run["accuracy_pct_per_pass"]


def evaluate(points, seeds, jobs):
    """Mean accuracy per target [%] at each point, over the seeds (all runs of all points in one pool)."""
    work = [(c, s, overrides_of(p)) for p in points for c in ("A", "B", "C") for s in seeds]
    acc = []
    with ProcessPoolExecutor(max(1, jobs)) as ex:
        for k, result in enumerate(ex.map(_job, work)):   # in order, so progress shows as runs finish
            acc.append(result)
            print(f"    run {k + 1}/{len(work)}: {work[k][0]} seed {work[k][1]} {result}", flush=True)
    out = []
    k = 0
    for _ in points:
        per_conf = {}
        for c in ("A", "B", "C"):
            per_conf[c] = np.mean(acc[k:k + len(seeds)], axis=0)
            k += len(seeds)
        out.append(np.array([per_conf[c][p - 1] for c, p in TARGETS]))
    return out


def markdown(result):
    """The fit's result (the JSON written by main) as markdown: residuals per target, sensitivities, the point."""
    names, targets = result["parameters"], result["targets"]
    jac = np.array(result["sensitivity_points_per_unit"])
    when = f"{result['when']} UTC, " if result.get("when") else ""
    load = f", load average {result['load_average']}" if result.get("load_average") else ""
    lines = ["# Joint fit of the RFID model against thesis Table 5.4 (bench/calibrate_rfid.py)", "",
             f"`{result['command']}`, seeds {', '.join(str(s) for s in result['seeds'])} "
             f"({when}{result['wall_s']:.0f} s of wall time{load}).", "",
             "Accuracy [%] (mean over the seeds) and d accuracy / d parameter [points per unit of the parameter] "
             "at the start point (forward differences on common seeds):", "",
             "| target | thesis | start | fit | residual (fit - thesis) | "
             + " | ".join(f"d/d {n}" for n in names) + " |",
             "|---|---|---|---|---|" + "---|" * len(names)]
    for k, t in enumerate(targets):
        lines.append(f"| {t[0]} pass {t[1:]} | {result['thesis'][k]:.1f} | {result['model_start'][k]:.2f} | "
                     f"{result['model_fit'][k]:.2f} | {result['residual'][k]:+.2f} | "
                     + " | ".join(f"{jac[k, j]:+.2f}" for j in range(len(names))) + " |")
    start_norm = float(np.linalg.norm(np.array(result["model_start"]) - np.array(result["thesis"])))
    fit_norm = float(np.linalg.norm(result["residual"]))
    lines += ["", f"Residual norm: {start_norm:.2f} points at the start, {fit_norm:.2f} at the fit. "
              f"Ordering A < B < C after passes 1 and 2 at the fit: {'yes' if result['ordering_ok'] else 'no'}; "
              "gaps " + ", ".join(f"{k} {v:+.2f}" for k, v in result["gaps"].items())
              + " (thesis B1-A1 +11.1, C1-B1 +1.9, B2-A2 +2.5, C2-B2 +0.7).", "",
              "| parameter | start | fit |", "|---|---|---|"]
    lines += [f"| `{n}` | {result['start'][j]:g} | {result['fit'][j]:.3f} |" for j, n in enumerate(names)]
    lines += ["", "The base point of each iteration and every trial step (the Jacobian's points: its columns):", "",
              "| point | " + " | ".join(targets) + " | residual norm |", "|---|" + "---|" * (len(targets) + 1)]
    for h in result["history"]:
        point = h.get("point") or h.get("trial")
        label = ("start" if "point" in h else "trial") + " " + ", ".join(f"{n.split('.')[-1]} {v:.3g}"
                                                                            for n, v in point.items())
        lines.append(f"| {label} | " + " | ".join(f"{v:.2f}" for v in h["model"]) + f" | {h['norm']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="1,2", help="comma-separated seeds (common to every point)")
    ap.add_argument("--params", default=",".join(PARAMETERS), help="fitted parameters (at most 6)")
    ap.add_argument("--iterations", type=int, default=1)
    ap.add_argument("--max-step", type=float, default=3.0, help="trust region: at most this many steps a parameter")
    ap.add_argument("--halvings", type=int, default=1, help="line-search halvings when a step does not improve")
    ap.add_argument("--start", action="append", default=[], help="start value name=value (default: RfidConfig's)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=os.path.join("out", "bench", "calibrate_rfid.json"))
    ap.add_argument("--table-from", metavar="JSON", help="only write the markdown table of an earlier fit's JSON")
    args = ap.parse_args(argv)
    if args.table_from:
        with open(args.table_from) as f:
            result = json.load(f)
        md = os.path.splitext(args.table_from)[0] + ".md"
        with open(md, "w") as f:
            f.write(markdown(result))
        print(f"wrote {md}")
        return 0
    names = [n for n in args.params.split(",") if n]
    unknown = [n for n in names if n not in PARAMETERS]
    if unknown:
        ap.error(f"unknown parameter(s) {unknown}; fittable: {', '.join(PARAMETERS)}")
    if len(names) > len(TARGETS):
        ap.error(f"at most {len(TARGETS)} parameters: there are {len(TARGETS)} independent targets")
    seeds = [int(s) for s in args.seeds.split(",")]
    base = RfidConfig()
    x = np.array([get_value(base, n) for n in names])
    for kv in args.start:
        name, _, value = kv.partition("=")
        if name not in names:
            ap.error(f"--start {name}: not a fitted parameter ({', '.join(names)})")
        x[names.index(name)] = float(value)
    RfidConfig.from_dict(overrides_of(dict(zip(names, x))))  # refuse a bad start before running anything
    steps = np.array([PARAMETERS[n][0] for n in names])
    lo = np.array([PARAMETERS[n][1] for n in names])
    hi = np.array([PARAMETERS[n][2] for n in names])
    thesis = np.array([THESIS_TABLE_5_4[c][p - 1] for c, p in TARGETS])
    t0 = time.time()
    history = []
    x_start, model_start, jac = x.copy(), None, None
    model = None
    for it in range(max(1, args.iterations)):
        points = [dict(zip(names, x))]
        for j in range(len(names)):
            xj = x.copy()
            xj[j] = xj[j] + steps[j] if xj[j] + steps[j] <= hi[j] else xj[j] - steps[j]
            points.append(dict(zip(names, xj)))
        results = evaluate(points, seeds, args.jobs)
        model = results[0]
        if model_start is None:
            model_start = model
        jac = np.column_stack([(results[j + 1] - model) / (points[j + 1][n] - x[j])
                               for j, n in enumerate(names)])
        resid = model - thesis
        history.append({"iteration": it, "point": dict(zip(names, x.tolist())), "model": model.tolist(),
                        "residual": resid.tolist(), "norm": float(np.linalg.norm(resid)),
                        "jacobian": jac.tolist()})
        print(f"iteration {it}: |residual| {np.linalg.norm(resid):.2f} points at {dict(zip(names, x.round(3)))}",
              flush=True)
        radius = args.max_step * steps
        sol = lsq_linear(jac, -resid, bounds=(np.maximum(lo - x, -radius), np.minimum(hi - x, radius)))
        delta = sol.x
        accepted = False
        for _ in range(1 + max(0, args.halvings)):
            trial = x + delta
            model_t = evaluate([dict(zip(names, trial))], seeds, args.jobs)[0]
            norm_t = float(np.linalg.norm(model_t - thesis))
            history.append({"iteration": it, "trial": dict(zip(names, trial.tolist())), "model": model_t.tolist(),
                            "residual": (model_t - thesis).tolist(), "norm": norm_t})
            print(f"  trial {dict(zip(names, trial.round(3)))}: |residual| {norm_t:.2f}", flush=True)
            if norm_t < np.linalg.norm(resid):
                x, model, accepted = trial, model_t, True
                break
            delta = delta / 2
        if not accepted:
            print("  no step lowered the residuals: the start point is kept (a local optimum of this search)")
            break
    resid = model - thesis
    print(f"\n{'target':8} {'thesis':>7} {'start':>7} {'fit':>7} {'resid':>7}   d acc / d parameter [points/unit]")
    print(f"{'':8} {'':>7} {'':>7} {'':>7} {'':>7}   " + " ".join(f"{n[-22:]:>22}" for n in names))
    for k, (c, p) in enumerate(TARGETS):
        print(f"{c} pass {p:<2} {thesis[k]:7.1f} {model_start[k]:7.2f} {model[k]:7.2f} {resid[k]:+7.2f}   "
              + " ".join(f"{jac[k, j]:22.3f}" for j in range(len(names))))
    print("\nparameter                      start      fit   bounds")
    for j, n in enumerate(names):
        print(f"{n:28} {x_start[j]:7.3f} {x[j]:8.3f}   [{lo[j]:g}, {hi[j]:g}]")
    gaps = {"B1-A1": model[2] - model[0], "C1-B1": model[4] - model[2], "B2-A2": model[3] - model[1],
            "C2-B2": model[5] - model[3]}
    order = bool(model[0] < model[2] < model[4] and model[1] < model[3] < model[5])
    print(f"\nordering A < B < C after passes 1 and 2: {'yes' if order else 'NO'}; gaps "
          + ", ".join(f"{k} {v:+.2f}" for k, v in gaps.items())
          + " (thesis B1-A1 +11.1, C1-B1 +1.9, B2-A2 +2.5, C2-B2 +0.7)")
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    with open(args.out, "w") as f:
        json.dump({"bench": "calibrate_rfid", "command": "tools/run python bench/calibrate_rfid.py "
                   + " ".join(argv if argv is not None else sys.argv[1:]),
                   "seeds": seeds, "targets": [f"{c}{p}" for c, p in TARGETS], "thesis": thesis.tolist(),
                   "parameters": names, "start": x_start.tolist(), "fit": x.tolist(),
                   "model_start": model_start.tolist(), "model_fit": model.tolist(), "residual": resid.tolist(),
                   "sensitivity_points_per_unit": jac.tolist(), "ordering_ok": order,
                   "gaps": {k: round(float(v), 2) for k, v in gaps.items()}, "history": history,
                   "wall_s": round(time.time() - t0, 1),
                   "when": datetime.datetime.utcnow().isoformat(timespec="seconds"),
                   "load_average": [round(v, 2) for v in os.getloadavg()]}, f, indent=2)
    with open(args.out) as f:
        written = json.load(f)
    with open(os.path.splitext(args.out)[0] + ".md", "w") as f:
        f.write(markdown(written))
    print(f"wrote {args.out} and its table ({time.time() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
