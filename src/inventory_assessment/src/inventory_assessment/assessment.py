"""Assessment of inventory rounds per zone: baselines, accuracies and figures of merit of §5.1.

`assess()` takes the data sets already read (inputs.py) and returns an Assessment: per zone the raw,
filtered and verified baselines (eqs 5.1, 5.3, 5.7), the alleged and verified misses (5.5, 5.6), the
layout measures (5.9 to 5.13) and, per round, the accuracies (5.2, 5.4, 5.8), the effective speed
(5.18) and the effective read speed (5.19). Which data sets each accuracy needs follows Table 5.1.

`ground_truth_accuracy()` is the call the task manager (and the demo) make to attach an accuracy to an
inventory when the true item list is known (in simulation, the world's items).
"""
from __future__ import annotations

import math
import os
import sqlite3
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from typing import Optional

from inventory_assessment import measures as eq
from inventory_assessment import zone_result
from inventory_assessment.epc import KIND_NOT_GS1, decode_epc
from inventory_assessment.inputs import HANDHELD, ROBOT, read_ground_truth, read_task_db
from inventory_assessment.issues import KEPT, InputError, Issue, IssueLog

BASELINES = ("raw", "filtered", "verified", "ground_truth")


def sku_of(epc):
    """The SKU an item id counts under: decoded EPC, or the SKU part of a synthetic verified-miss id."""
    if "#verified" in epc:
        return epc.split("#verified")[0]
    return decode_epc(epc).sku


@dataclass
class RoundResult:
    device: str
    name: str
    zone: str
    size: int                         # |I_i| (every EPC read in the round)
    in_zone: Optional[int]               # |I_i ⊂ Z_z| (None without a zones file)
    duration_s: Optional[float]
    distance_m: Optional[float]
    accuracy: dict = field(default_factory=dict)   # baseline name -> Acc(I_i) in [0, 1]
    speed_m_s: Optional[float] = None                 # v = d / Δt
    effective_speed_m_s: Optional[float] = None       # eq. 5.18 with the baseline in use
    effective_read_speed: Optional[float] = None      # eq. 5.19 [items/s]
    t100_s: Optional[float] = None                    # eq. 5.17: Δt / η(Acc)
    curve_t_s: list = field(default_factory=list)  # Fig 5.4: accuracy over time, baseline in use
    curve_acc: list = field(default_factory=list)
    source: str = ""


@dataclass
class ZoneAssessment:
    zone: str
    baseline_in_use: str
    sizes: dict = field(default_factory=dict)          # baseline name -> |B|
    n_robot_rounds: int = 0
    n_handheld_rounds: int = 0
    product_types: Optional[int] = None                    # |Z_z|
    perpetual_items: Optional[int] = None                  # Σ quantities of P_z
    alleged_misses: dict = field(default_factory=dict)  # eq. 5.5, SKU -> count
    surplus: dict = field(default_factory=dict)         # SKU -> identified beyond P_z
    verified_misses: list = field(default_factory=list)  # eq. 5.6, item ids
    verification_excess: dict = field(default_factory=dict)
    verification_given: bool = False
    area_m2: Optional[float] = None
    aisles_length_m: Optional[float] = None                # eq. 5.9
    intricacy: Optional[float] = None                      # eq. 5.10
    items_density: Optional[float] = None                  # eq. 5.11
    lineal_density: Optional[float] = None                 # eq. 5.12
    baseline_growth: list = field(default_factory=list)  # |B_filtered| (or raw) as rounds are added
    not_gs1: int = 0                                     # EPCs of the zone's rounds that are not GS1 codes
    out_of_zone: int = 0                                 # EPCs read but not of the zone's product types
    rounds: list = field(default_factory=list)


@dataclass
class Assessment:
    zones: dict                       # zone -> ZoneAssessment
    issues: list                      # Issue
    baseline_choice: str
    inputs: dict = field(default_factory=dict)  # what was given (for the report)
    not_gs1_examples: list = field(default_factory=list)


def _nan_to_none(v):
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v


def _pick_baseline(choice, available):
    if choice != "auto":
        return choice if choice in available else None
    for b in ("verified", "filtered", "raw"):
        if b in available:
            return b
    return None


def assess(rounds, zones=None, perpetual=None, verification=None, layout=None, ground_truth=None,
           baseline="auto", issues=None, inputs=None):
    """Assess robot and handheld rounds.

    rounds: list of inputs.Round; zones: {zone: set of SKUs} (Z); perpetual: {SKU: quantity} (P_1..n);
    verification: {zone: {SKU: [EPC or None]}} of items found and readable; layout: {zone: Layout};
    ground_truth: {EPC: zone or ""}; baseline: "auto" (verified, else filtered, else raw, as Table 5.1
    allows) or one of BASELINES for accuracy curves, effective speeds and densities.
    """
    log = issues if issues is not None else IssueLog()
    zones = zones or {}
    layout = layout or {}
    by_zone = defaultdict(list)
    known = set(zones) | {r.zone for r in rounds if r.zone}
    for r in rounds:
        if not r.zone:
            if len(known) == 1:
                r.zone = next(iter(known))
            else:
                log.add(r.source, None, "zone", f"round {r.name} ({r.device}) has no zone and there are "
                        f"{len(known)} zones; give it as ZONE=FILE")
                continue
        by_zone[r.zone].append(r)
    result = {}
    examples = []
    for zone in sorted(by_zone):
        rs = sorted(by_zone[zone], key=lambda r: (r.device != ROBOT, r.name))
        robot = [r.epcs for r in rs if r.device == ROBOT]
        hand = [r.epcs for r in rs if r.device == HANDHELD]
        za = ZoneAssessment(zone, "", n_robot_rounds=len(robot), n_handheld_rounds=len(hand))
        baselines = {"raw": eq.raw_baseline(hand, robot)}  # eq. 5.1
        not_gs1 = [e for e in baselines["raw"] if decode_epc(e).kind == KIND_NOT_GS1]
        za.not_gs1 = len(not_gs1)
        examples.extend(not_gs1[: max(0, 5 - len(examples))])
        zskus = zones.get(zone)
        if zones and zskus is None:
            log.add("zones", None, "zone", f"zone {zone} has no product types in the zones file; its filtered and "
                    "verified accuracies are not computed", KEPT)
        if zskus is not None:
            za.product_types = len(zskus)
            baselines["filtered"] = eq.filtered_baseline(hand, robot, zskus, sku_of)  # eq. 5.3
            za.out_of_zone = len(baselines["raw"]) - len(baselines["filtered"])
            if perpetual is not None:
                pz = eq.perpetual_in_zone(perpetual, zskus)
                za.perpetual_items = sum(pz.values())
                za.alleged_misses = eq.alleged_misses(pz, baselines["filtered"], sku_of)  # eq. 5.5
                za.surplus = eq.surplus(pz, baselines["filtered"], sku_of, zskus)
                if verification is not None:
                    za.verification_given = True
                    found = verification.get(zone, {})
                    misses, excess = eq.verified_misses(za.alleged_misses, found, baselines["filtered"])  # eq. 5.6
                    za.verified_misses = sorted(misses)
                    za.verification_excess = excess
                    for sku, n in excess.items():
                        log.add("verification", None, "sku", f"zone {zone}: {n} item(s) of SKU {sku} found beyond the "
                                f"{za.alleged_misses.get(sku, 0)} alleged misses (or already identified); not counted")
                    baselines["verified"] = eq.verified_baseline(baselines["filtered"], misses)  # eq. 5.7
        if ground_truth is not None:
            gt = {e for e, z in ground_truth.items() if z == zone}
            if not any(ground_truth.values()):  # no zones in the ground truth: restrict by product types
                gt = eq.filter_to_zone(ground_truth, zskus, sku_of) if zskus is not None else set(ground_truth)
            baselines["ground_truth"] = gt
        za.sizes = {k: len(v) for k, v in baselines.items()}
        use = _pick_baseline(baseline, baselines)
        za.baseline_in_use = use or ""
        if use is None:
            log.add("baseline", None, None, f"zone {zone}: baseline '{baseline}' needs data that was not given "
                    "(Table 5.1); accuracies other than raw are not computed", KEPT)
            use = "raw"
            za.baseline_in_use = "raw"
        b = baselines[use]
        growth_key = "filtered" if "filtered" in baselines else "raw"
        acc_rounds = []
        for r in rs:  # eq. 5.3's stopping rule: the baseline increment as rounds are added
            acc_rounds.append(r.epcs)
            grow = eq.raw_baseline(acc_rounds, [])
            if growth_key == "filtered":
                grow = eq.filter_to_zone(grow, zskus, sku_of)
            za.baseline_growth.append(len(grow))
        lay = layout.get(zone)
        if lay is not None:
            za.area_m2, za.aisles_length_m = lay.area_m2, lay.aisles_length_m
            if lay.area_m2 and lay.aisles_length_m:
                za.intricacy = eq.intricacy(lay.aisles_length_m, lay.area_m2)  # eq. 5.10
            if lay.area_m2:
                za.items_density = _nan_to_none(eq.items_density(len(b), lay.area_m2))  # eq. 5.11
            if lay.aisles_length_m:
                za.lineal_density = _nan_to_none(eq.items_lineal_density(len(b), lay.aisles_length_m))  # eq. 5.12
        for r in rs:
            epcs = r.epcs
            rr = RoundResult(r.device, r.name, zone, len(epcs),
                             len(eq.filter_to_zone(epcs, zskus, sku_of)) if zskus is not None else None,
                             _nan_to_none(r.effective_duration()), r.distance_m, source=r.source)
            rr.accuracy = {k: _nan_to_none(eq.accuracy(epcs, v)) for k, v in baselines.items()}
            acc = rr.accuracy.get(use)
            dt = rr.duration_s
            if dt:
                if r.distance_m is not None:
                    rr.speed_m_s = eq.speed(r.distance_m, dt)
                if acc is not None and za.aisles_length_m:
                    rr.effective_speed_m_s = eq.effective_speed(za.aisles_length_m, dt, acc)  # eq. 5.18
                if acc is not None:
                    rr.t100_s = _nan_to_none(eq.time_for_full_accuracy(dt, acc))
                    if rr.t100_s == math.inf:
                        rr.t100_s = None
                # eq. 5.19 counts the round's identifications of the zone in scope (|I_i ∩ B|)
                rr.effective_read_speed = eq.effective_read_speed(len(epcs & b), dt)
            t, a = eq.accuracy_over_time(r.first_seen, b, t0_s=r.start_s)
            rr.curve_t_s, rr.curve_acc = t.tolist(), a.tolist()
            za.rounds.append(rr)
        result[zone] = za
    return Assessment(result, list(log), baseline, inputs or {}, examples)


# ------------------------------------------------------------------------------------ ground truth API
@dataclass
class GroundTruthAccuracy:
    accuracy: Optional[float]   # |I ∩ GT| / |GT| in [0, 1]; None when the ground truth is empty
    identified: int          # |I ∩ GT|
    ground_truth: int        # |GT|
    missed: list             # GT \ I, sorted EPCs
    out_of_scope: int        # |I \ GT|: read but not in the ground truth (neighbouring zones)
    zone: str = ""


def _ground_truth_mapping(ground_truth, log):
    if isinstance(ground_truth, (str, os.PathLike)):
        return read_ground_truth(ground_truth, log)
    if isinstance(ground_truth, dict):
        return {str(k).upper(): v or "" for k, v in ground_truth.items()}
    return {str(e).upper(): "" for e in ground_truth}


def ground_truth_accuracy(inventory_epcs, ground_truth, zone=""):
    """Accuracy of one inventory against the true item list (in simulation, the world's items).

    inventory_epcs: iterable of EPCs (upper-case hex); ground_truth: a CSV path (epc, zone, x, y, z),
    a {EPC: zone} mapping or an iterable of EPCs; zone: restrict the ground truth to the items of that
    zone ("" = all items). Returns a GroundTruthAccuracy. Pure: no ROS, no side effects.
    """
    gt_map = _ground_truth_mapping(ground_truth, IssueLog())
    gt = {e for e, z in gt_map.items() if not zone or z == zone}
    inv = {str(e).upper() for e in inventory_epcs}
    hit = inv & gt
    return GroundTruthAccuracy(len(hit) / len(gt) if gt else None, len(hit), len(gt), sorted(gt - inv),
                               len(inv - gt), zone)


def task_ground_truth_accuracy(db_path, task_id, ground_truth):
    """{zone: GroundTruthAccuracy} of one task of the task database, one entry per zone of the task."""
    log = IssueLog()
    gt_map = _ground_truth_mapping(ground_truth, log)
    results = task_zone_results_from_file(db_path, task_id, gt_map)
    if results:   # the task recorded its zones: the zone's own items, as every tool counts them
        return {r.zone: GroundTruthAccuracy(accuracy=None if not r.reference else r.found / len(r.reference),
                                            identified=r.found or 0, ground_truth=len(r.reference or ()),
                                            missed=list(r.missing or ()), out_of_scope=len(r.other), zone=r.zone)
                for r in results}
    out = {}
    for r in read_task_db(db_path, log, [task_id]):
        out[r.zone] = ground_truth_accuracy(r.epcs, gt_map, r.zone if any(gt_map.values()) else "")
    return out


def task_zone_results_from_file(db_path, task_id, gt_map=None):
    """The ZoneResults of a task of a task database file (inventory_assessment.zone_result), with the ground truth
    ({EPC: zone}) as each zone's reference when given; [] when the task recorded no zones."""
    if not os.path.exists(db_path):
        raise InputError(Issue(str(db_path), None, None, "no such task database; check the path"))
    references = None
    if gt_map is not None:
        references = {}
        for epc, zone in gt_map.items():
            references.setdefault(zone, set()).add(epc)
        references = {z: frozenset(e) for z, e in references.items()}
    con = sqlite3.connect(f"file:{db_path}?mode=ro", uri=True)
    try:
        results = zone_result.task_zone_results(con, task_id)
        if references is not None:   # a zone the ground truth does not list has none of its items
            results = zone_result.zone_results(zone_result.load_task_zones(con, task_id),
                                               {r.zone: references.get(r.zone, frozenset()) for r in results})
    except (sqlite3.Error, ValueError) as exc:
        raise InputError(Issue(str(db_path), None, "task_zones", f"cannot read the task's zones ({exc})")) from exc
    finally:
        con.close()
    return results


def decode_summary(epcs):
    """Counter of decoding kinds and schemes over EPCs (for the `decode` command and the report)."""
    return Counter((decode_epc(e).kind, decode_epc(e).scheme) for e in epcs)
