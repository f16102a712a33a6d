"""Hand-computed cases for eqs 5.1 to 5.19 and property tests (hypothesis)."""
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inventory_assessment import measures as eq

SKU = {"a1": "A", "a2": "A", "a3": "A", "b1": "B", "b2": "B", "c1": "C", "x1": "X"}.get


def test_raw_baseline_is_the_union_of_all_rounds_eq_5_1():
    assert eq.raw_baseline([{"a1", "b1"}, {"b1", "c1"}], [{"a1", "x1"}]) == {"a1", "b1", "c1", "x1"}


def test_raw_accuracy_eq_5_2():
    b = eq.raw_baseline([{"a1", "b1"}], [{"a1", "x1", "c1"}])  # 4 items
    assert eq.accuracy({"a1", "x1", "c1"}, b) == pytest.approx(3 / 4)
    assert eq.accuracy({"a1", "b1"}, b) == pytest.approx(2 / 4)
    assert math.isnan(eq.accuracy({"a1"}, set()))


def test_filtered_baseline_keeps_the_zone_product_types_eq_5_3_and_5_4():
    b = eq.filtered_baseline([{"a1", "b1"}], [{"a1", "a2", "x1"}], {"A", "B"}, SKU)
    assert b == {"a1", "a2", "b1"}  # x1 belongs to a neighbouring zone
    assert eq.accuracy({"a1", "a2", "x1"}, b) == pytest.approx(2 / 3)  # robot round
    assert eq.accuracy({"a1", "b1"}, b) == pytest.approx(2 / 3)          # handheld round


def test_alleged_misses_are_a_multiset_difference_eq_5_5():
    p = eq.perpetual_in_zone({"A": 3, "B": 1, "C": 4}, {"A", "B"})
    assert p == {"A": 3, "B": 1}
    # A: 3 listed, 2 identified -> 1 alleged; B: 1 listed, 1 identified -> none
    assert eq.alleged_misses(p, {"a1", "a2", "b1"}, SKU) == {"A": 1}
    # the record is low for B when 2 are identified
    assert eq.surplus({"A": 3, "B": 1}, {"a1", "b1", "b2"}, SKU, {"A", "B"}) == {"B": 1}


def test_verified_misses_and_baseline_eq_5_6_to_5_8():
    bf = {"a1", "b1"}
    alleged = {"A": 2, "B": 1}
    # A: two found and readable (one EPC noted, one not), B: one found but its EPC is already identified
    m, excess = eq.verified_misses(alleged, {"A": ["a2", None], "B": ["b1"]}, bf)
    assert m == {"a2", "A#verified2"}
    assert excess == {}
    bv = eq.verified_baseline(bf, m)
    assert len(bv) == 4
    assert eq.accuracy({"a1", "b1"}, bv) == pytest.approx(2 / 4)
    # at most M̂[sku] items of a SKU count
    m2, excess2 = eq.verified_misses({"A": 1}, {"A": [None, None, None]}, bf)
    assert len(m2) == 1 and excess2 == {"A": 2}


def test_layout_measures_eqs_5_9_to_5_13():
    # Table 5.8 zone A: A = 140 m², L = 72 m, 2,300 items
    assert eq.aisles_length([30.0, 30.0, 12.0]) == pytest.approx(72.0)
    assert eq.intricacy(72.0, 140.0) == pytest.approx(0.514, abs=1e-3)  # Table 5.8: 0.51
    sigma = eq.items_density(2300, 140.0)
    assert sigma == pytest.approx(16.43, abs=0.01)  # Table 5.8: 16
    lam = eq.items_lineal_density(2300, 72.0)
    assert lam == pytest.approx(31.94, abs=0.01)
    assert eq.intricacy_from_densities(sigma, lam) == pytest.approx(eq.intricacy(72.0, 140.0))
    # the verification setting, Table 5.2: 3,115 items in 12 m² -> 260 items/m²
    assert eq.items_density(3115, 12.0) == pytest.approx(259.6, abs=0.1)


def test_eta_and_time_model_eqs_5_15_to_5_17():
    assert eq.eta(1.0) == 1.0
    assert eq.eta(0.0) == 0.0
    assert eq.eta(0.5) == pytest.approx(math.sqrt(2) - 1)
    # eq. 5.15 and 5.16 are inverse: Acc(t) = log2(t/t100 + 1) <=> t/t100 = 2^Acc - 1
    assert float(eq.accuracy_log_model(0.5 * 100, 100)) == pytest.approx(math.log2(1.5))
    assert eq.time_for_full_accuracy(235.0, 0.993) == pytest.approx(235.0 / (2 ** 0.993 - 1))


def test_table_5_6_figures_of_merit_eqs_5_14_5_18_5_19():
    # Table 5.6, robot: Acc 99.3 %, ΔT 235 s, aisles 5.0 m (Table 5.2), travelled 11.0 m
    assert eq.speed(11.0, 235.0) == pytest.approx(0.047, abs=5e-4)
    assert eq.effective_speed(5.0, 235.0, 0.993) == pytest.approx(0.021, abs=5e-4)
    # 99.3 % of 3,115 books = 3,093 items in 235 s -> 13.2 items/s
    assert eq.effective_read_speed(round(0.993 * 3115), 235.0) == pytest.approx(13.2, abs=0.05)
    # handheld: ΔT 598 s, 5.0 m: v = v_eff ≈ 0.008 m/s, rs_eff 5.2 items/s
    assert eq.speed(5.0, 598.0) == pytest.approx(0.008, abs=5e-4)
    assert eq.effective_speed(5.0, 598.0, 0.993) == pytest.approx(0.008, abs=5e-4)
    assert eq.effective_read_speed(round(0.993 * 3115), 598.0) == pytest.approx(5.2, abs=0.05)
    assert math.isnan(eq.effective_speed(5.0, 0.0, 1.0))


def test_accuracy_over_time_fig_5_4():
    t, acc = eq.accuracy_over_time({"a1": 10.0, "a2": 12.0, "x1": 11.0, "b1": 20.0}, {"a1", "a2", "b1", "c1"},
                                   t0_s=5.0)
    assert list(t) == [0.0, 5.0, 7.0, 15.0]
    assert list(acc) == [0.0, 0.25, 0.5, 0.75]
    t2, _ = eq.accuracy_over_time({"a1": 10.0}, {"a1"})
    assert list(t2) == [0.0, 0.0]


epcs = st.sets(st.sampled_from([f"e{i}" for i in range(30)]), max_size=30)


@settings(deadline=None)  # a loaded shared machine must not fail a property on time
@given(st.lists(epcs, max_size=5), st.lists(epcs, max_size=5), epcs)
def test_accuracies_lie_in_0_1(hand, robot, inventory):
    b = eq.raw_baseline(hand, robot)
    zone = {f"e{i}" for i in range(0, 30, 2)}
    bf = eq.filtered_baseline(hand, robot, zone, lambda e: e)
    for base in (b, bf):
        acc = eq.accuracy(inventory, base)
        assert math.isnan(acc) if not base else 0.0 <= acc <= 1.0


@settings(deadline=None)  # a loaded shared machine must not fail a property on time
@given(st.lists(epcs, max_size=4), st.lists(epcs, max_size=4), epcs,
       st.dictionaries(st.sampled_from("ABC"), st.integers(0, 12)),
       st.dictionaries(st.sampled_from("ABC"), st.lists(st.none() | st.sampled_from(["e1", "e2", "e3"]), max_size=5)))
def test_adding_rounds_never_shrinks_a_baseline(hand, robot, extra, perpetual, found):
    def sku(e):
        return "ABC"[int(e.split("#")[0][1:]) % 3] if e.startswith("e") else e.split("#")[0]

    zone = {"A", "B"}

    def baselines(h):
        raw = eq.raw_baseline(h, robot)
        bf = eq.filter_to_zone(raw, zone, sku)
        m, _ = eq.verified_misses(eq.alleged_misses(eq.perpetual_in_zone(perpetual, zone), bf, sku),
                                  {k: [e for e in v if e is None or sku(e) == k] for k, v in found.items()}, bf)
        return len(raw), len(bf), len(eq.verified_baseline(bf, m))

    before, after = baselines(hand), baselines([*hand, extra])
    assert all(a >= b for a, b in zip(after, before))


@settings(deadline=None)  # a loaded shared machine must not fail a property on time
@given(st.floats(0, 1), st.floats(0, 1))
def test_eta_is_increasing_and_in_0_1(a, b):
    assert 0.0 <= eq.eta(a) <= 1.0
    if a <= b:
        assert eq.eta(a) <= eq.eta(b)  # monotone in floating point
    if b - a > 1e-9:
        assert eq.eta(a) < eq.eta(b)  # strictly increasing beyond float resolution
