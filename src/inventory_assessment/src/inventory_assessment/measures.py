"""The equations of thesis §5.1, one function each, on plain sets, counts and numbers.

Sets hold item identifiers (EPCs; a verified miss with no EPC has a synthetic id, see
`verified_misses`). A perpetual inventory is a mapping SKU -> quantity; `sku_of` maps an item id to
its SKU. Units: metres, square metres, seconds.
"""
from __future__ import annotations

import math
from collections import Counter
from typing import Iterable, Mapping

import numpy as np


def raw_baseline(handheld_rounds: Iterable[Iterable[str]], robot_rounds: Iterable[Iterable[str]]):
    """eq. 5.1: B_raw = (∪ H_i) ∪ (∪ R_i)."""
    out = set()
    for r in handheld_rounds:
        out.update(r)
    for r in robot_rounds:
        out.update(r)
    return out


def accuracy(inventory: Iterable[str], baseline: set):
    """eqs. 5.2, 5.4, 5.8: Acc(I_i) = |I_i ∩ B| / |B|; NaN when the baseline is empty (undefined)."""
    if not baseline:
        return math.nan
    return len(set(inventory) & baseline) / len(baseline)


def filter_to_zone(items: Iterable[str], zone_skus: set, sku_of):
    """eq. 5.3's restriction '⊂ Z_n': the items whose product type belongs to the zone."""
    return {e for e in items if sku_of(e) in zone_skus}


def filtered_baseline(handheld_rounds, robot_rounds, zone_skus: set, sku_of):
    """eq. 5.3: B_filtered = B_raw ⊂ Z_n."""
    return filter_to_zone(raw_baseline(handheld_rounds, robot_rounds), zone_skus, sku_of)


def perpetual_in_zone(perpetual: Mapping[str, int], zone_skus: set):
    """eq. 5.5's P_z = P_1..n ⊂ Z_n: the perpetual inventory lines of the zone's product types."""
    return {sku: q for sku, q in perpetual.items() if sku in zone_skus}


def alleged_misses(perpetual_zone: Mapping[str, int], baseline_filtered: set, sku_of):
    """eq. 5.5: M̂ = P_z \\ B_filtered, per product type: how many items of each SKU the perpetual
    inventory lists beyond those identified ({sku: count}, counts > 0 only).

    The perpetual inventory knows SKUs and quantities, not EPCs, so the set difference is one of
    multisets: an SKU listed 5 times and identified 3 times leaves 2 alleged misses.
    """
    found = Counter(sku_of(e) for e in baseline_filtered)
    return {sku: q - found[sku] for sku, q in perpetual_zone.items() if q - found[sku] > 0}


def surplus(perpetual_zone: Mapping[str, int], baseline_filtered: set, sku_of, zone_skus: set):
    """The other discrepancy of §5.1.1: SKUs identified more often than the perpetual inventory lists
    ({sku: excess}); the items are present (RFID has no false positives), so the record is wrong."""
    found = Counter(sku_of(e) for e in baseline_filtered)
    return {sku: n - perpetual_zone.get(sku, 0) for sku, n in found.items()
            if sku in zone_skus and n > perpetual_zone.get(sku, 0)}


def verified_misses(alleged: Mapping[str, int], found_readable: Mapping[str, list], baseline_filtered: set):
    """eq. 5.6: M = {m̂ ∈ M̂ | m̂ is found and detectable}.

    `found_readable` maps a SKU to the items of that SKU that the manual search found and an RFID
    handheld could read: each entry an EPC (when noted at verification) or None. An EPC already in
    B_filtered is no miss; per SKU at most M̂[sku] items count (only alleged misses are searched for).
    Items without EPC get the synthetic id '<sku>#verified<k>'. Returns (M, excess) where excess maps a
    SKU to the entries beyond M̂ that were not counted.
    """
    misses, excess = set(), {}
    for sku, entries in found_readable.items():
        room = alleged.get(sku, 0)
        fresh = [e for e in entries if e is None or e not in baseline_filtered]
        for k, epc in enumerate(fresh):
            if k >= room:
                excess[sku] = len(fresh) - room
                break
            misses.add(epc if epc is not None else f"{sku}#verified{k + 1}")
    return misses, excess


def verified_baseline(baseline_filtered: set, misses: set):
    """eq. 5.7: B_verified = B_filtered ∪ M."""
    return set(baseline_filtered) | set(misses)


def aisles_length(aisle_lengths_m: Iterable[float]):
    """eq. 5.9: L_aisles = Σ ℓ_i [m]."""
    return float(sum(aisle_lengths_m))


def intricacy(aisles_length_m, area_m2):
    """eq. 5.10: Intricacy = L / A [m/m²]."""
    return aisles_length_m / area_m2 if area_m2 else math.nan


def items_density(baseline_size, area_m2):
    """eq. 5.11: σ_items = |B| / A [items/m²]."""
    return baseline_size / area_m2 if area_m2 else math.nan


def items_lineal_density(baseline_size, aisles_length_m):
    """eq. 5.12: λ_items = |B| / L_aisles [items/m]."""
    return baseline_size / aisles_length_m if aisles_length_m else math.nan


def intricacy_from_densities(sigma_items, lambda_items):
    """eq. 5.13: Intricacy = σ_items / λ_items [m/m²]."""
    return sigma_items / lambda_items if lambda_items else math.nan


def eta(acc):
    """eq. 5.17: η(Acc) = 2^Acc − 1, the share of t100 an inventory of accuracy Acc took (eq. 5.16)."""
    return 2.0 ** acc - 1.0


def accuracy_log_model(t_s, t100_s):
    """eq. 5.15: Acc(t) ≈ log2(t / t100 + 1)."""
    return np.log2(np.asarray(t_s, dtype=float) / t100_s + 1.0)


def time_for_full_accuracy(duration_s, acc):
    """eq. 5.17 solved for t100 = Δt / η(Acc) [s]: the duration a 100 % inventory would have taken."""
    e = eta(acc)
    return duration_s / e if e > 0 else math.inf


def speed(distance_m, duration_s):
    """v = d / Δt [m/s] (Table 5.6, Fig 5.9f): travelled distance over duration."""
    return distance_m / duration_s if duration_s else math.nan


def effective_speed(aisles_length_m, duration_s, acc):
    """eqs. 5.14, 5.18: v_eff = L / Δt · (2^Acc − 1) [m/s], L the aisles length (not the travelled distance)."""
    return aisles_length_m / duration_s * eta(acc) if duration_s else math.nan


def effective_read_speed(inventory_size, duration_s):
    """eq. 5.19: rs_eff = |I_i| / Δt [items/s]."""
    return inventory_size / duration_s if duration_s else math.nan


def accuracy_over_time(first_seen_s: Mapping[str, float], baseline: set, t0_s=None, n_points=200):
    """Fig 5.4: Acc(t) = |{e ∈ I ∩ B : first_seen(e) ≤ t0 + t}| / |B|, as (t [s], acc) arrays.

    The curve steps at every new identification of a baseline item; it is sampled at those steps
    (decimated to about `n_points`) plus t = 0. Items with no stamp are left out of the curve.
    """
    stamps = np.sort(np.array([t for e, t in first_seen_s.items() if e in baseline and t is not None], dtype=float))
    if not baseline or stamps.size == 0:
        return np.zeros(0), np.zeros(0)
    start = stamps[0] if t0_s is None else float(t0_s)
    t = stamps - start
    acc = np.arange(1, stamps.size + 1) / len(baseline)
    if stamps.size > n_points:
        idx = np.unique(np.linspace(0, stamps.size - 1, n_points).round().astype(int))
        t, acc = t[idx], acc[idx]
    return np.concatenate([[0.0], t]), np.concatenate([[0.0], acc])
