"""What a mission found in each zone: the one definition every tool uses (issue 18, thesis §5.1.1).

The mission manager (its action result), the task manager (the task database), the demo, the interface's
reports and this package's command line all compute a zone's result here, from the same inputs, so the same
task shows the same numbers everywhere. Plain Python (no ROS): inventory_assessment installs without ROS.

Inputs, per zone of a task, in mission order:
- the raw items R_z: the distinct EPCs read while the robot was in the zone (an item read from two zones is in
  both raw sets; linked zones read each other's shelves through the racks);
- the zone's filter from the site configuration (site.yaml, per zone):
  - `products`: the zone's product types Z_z (§5.1.1), as GTIN-8/12/13/14 codes (or EPC pure identity URIs);
  - `expected`: a CSV file whose `epc` column lists the items expected in the zone (the perpetual inventory or the
    previous inventory), path relative to the site folder.

The rule:
- own items = the raw items that belong to the zone: whose SKU (decoded from the EPC) is among `products` when
  the zone lists products, else whose EPC is in the `expected` list (the filtered inventory, eq. 5.3 with a
  single round);
- items of other zones = the raw items that are not the zone's own; each is named with the first zone of the task
  whose filter claims it, or none (an item no zone claims);
- with an `expected` list (or a reference given to the tool, e.g. a simulated world's ground truth), found =
  own items in the reference, missing = reference items not among the own items, accuracy = 100 |found| /
  |reference| in percent (eq. 5.4 against that reference);
- a zone with neither key has no filter: its own items are unknown, and every report says so instead of
  presenting the raw count as the zone's stock.
"""
from __future__ import annotations

import csv
import dataclasses
import json
import os
from typing import Dict, FrozenSet, List, Optional, Sequence, Tuple

from inventory_assessment.epc import decode_epc, gtin_check_digit_ok, normalise_epc, normalise_sku

FILTER_PRODUCTS, FILTER_EXPECTED, FILTER_NONE = "products", "expected", "none"

NO_FILTER_NOTE = ("no product filter or expected list for this zone in site.yaml: the items read here include "
                  "other zones' items and are not this zone's stock")


class ZoneFilterError(ValueError):
    """A zone's `products` or `expected` entry that cannot be used; the message names the file and the key."""


@dataclasses.dataclass(frozen=True)
class ZoneFilter:
    """The site's definition of what belongs to one zone (None: the key is not given)."""

    products: Optional[FrozenSet[str]] = None   # SKUs (GTIN-14 or EPC pure identity URIs)
    expected: Optional[FrozenSet[str]] = None   # EPCs (upper-case hex)

    @property
    def kind(self):
        if self.products is not None:
            return FILTER_PRODUCTS
        if self.expected is not None:
            return FILTER_EXPECTED
        return FILTER_NONE

    def belongs(self, epc):
        """True/False whether `epc` belongs to the zone, None when the zone has no filter."""
        if self.products is not None:   # a code that is not hex (never from a GS1 reader) is its own SKU
            hex_epc = normalise_epc(epc)
            return (decode_epc(hex_epc).sku if hex_epc else epc) in self.products
        if self.expected is not None:
            return epc in self.expected
        return None

    def to_json(self):
        data = {}
        if self.products is not None:
            data["products"] = sorted(self.products)
        if self.expected is not None:
            data["expected"] = sorted(self.expected)
        return json.dumps(data, separators=(",", ":"))

    @classmethod
    def from_json(cls, text):
        """The filter as kept in a task database or a mission result ('' or '{}': no filter)."""
        data = json.loads(text) if text else {}
        if not isinstance(data, dict):
            raise ZoneFilterError(f"zone filter: expected a JSON object, got {text[:60]!r}")
        products, expected = data.get("products"), data.get("expected")
        return cls(products=None if products is None else frozenset(str(p) for p in products),
                   expected=None if expected is None else frozenset(str(e) for e in expected))


def read_expected_file(path):
    """The EPCs of an expected-items CSV (header row with an `epc` column, UTF-8); refused naming file and line."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.DictReader(f)
            if not reader.fieldnames or "epc" not in [n.strip().lower() for n in reader.fieldnames]:
                raise ZoneFilterError(f"{path}: line 1: expected a header row with an 'epc' column, got "
                                      f"{reader.fieldnames}")
            column = next(n for n in reader.fieldnames if n.strip().lower() == "epc")
            epcs = set()
            for row in reader:
                epc = normalise_epc(row.get(column) or "")
                if epc is None:
                    raise ZoneFilterError(f"{path}: line {reader.line_num}: column 'epc' must be a hexadecimal "
                                          f"EPC, got {row.get(column)!r}")
                epcs.add(epc)
    except OSError as err:
        raise ZoneFilterError(f"{path}: cannot read the expected list ({err.strerror}); fix the zone's 'expected' "
                              "path (relative to the site folder)") from None
    except UnicodeDecodeError as err:
        raise ZoneFilterError(f"{path}: not UTF-8 text (byte {err.start}); save the file as UTF-8") from None
    return frozenset(epcs)


def parse_zone_filter(raw_zone, site_dir, where):
    """The filter of one site.yaml zone mapping (`products`, `expected`), validated; `where` names it."""
    products = raw_zone.get("products")
    if products is not None:
        if not isinstance(products, list) or not products:
            raise ZoneFilterError(f"{where}: key 'products' must be a non-empty list of GTINs (the zone's product "
                                  f"types), got {products!r}")
        skus = set()
        for i, code in enumerate(products):
            # a bare number in YAML loses its leading zeros (or reads as octal): GTINs are strings
            sku = normalise_sku(code) if isinstance(code, str) else ""
            gtin = sku.isdigit() and len(sku) == 14 and gtin_check_digit_ok(sku)
            if not (gtin or sku.startswith("urn:epc:id:")):
                raise ZoneFilterError(f"{where}: products[{i}]: expected a GTIN-8/12/13/14 with a valid check digit "
                                      f"(write it quoted) or an EPC pure identity URI, got {code!r}")
            skus.add(sku)
        products = frozenset(skus)
    expected = raw_zone.get("expected")
    if expected is not None:
        if not isinstance(expected, str) or not expected:
            raise ZoneFilterError(f"{where}: key 'expected' must be the path of a CSV file with an 'epc' column, "
                                  f"relative to the site folder, got {expected!r}")
        expected = read_expected_file(os.path.join(site_dir, expected))
    return ZoneFilter(products=products, expected=expected)


@dataclasses.dataclass(frozen=True)
class ZoneInput:
    """One zone of a task as recorded: its name, whether it was inventoried, its raw EPCs and its filter."""

    zone: str
    selected: bool
    raw: FrozenSet[str]
    filter: ZoneFilter = dataclasses.field(default_factory=ZoneFilter)


@dataclasses.dataclass(frozen=True)
class ZoneResult:
    zone: str
    selected: bool
    filter: str                          # FILTER_PRODUCTS, FILTER_EXPECTED or FILTER_NONE
    raw: Tuple[str, ...]                 # read while in the zone, sorted
    own: Optional[Tuple[str, ...]]       # the zone's own items; None without a filter
    other: Dict[str, str]                # items of other zones seen from here: EPC -> owning zone ('' unknown)
    reference: Optional[Tuple[str, ...]] = None   # expected items, when a reference exists
    missing: Optional[Tuple[str, ...]] = None     # reference items not found here

    @property
    def found(self):
        if self.reference is None or self.own is None:
            return None
        return len(self.reference) - len(self.missing)

    @property
    def accuracy_pct(self):
        """Found items of the reference, in percent (0..100); None without a reference."""
        if self.reference is None or self.own is None:
            return None
        return 100.0 * self.found / len(self.reference) if self.reference else 100.0

    @property
    def note(self):
        return NO_FILTER_NOTE if self.filter == FILTER_NONE else ""

    def counts(self):
        """The numbers every tool shows for the zone (what the agreement test compares)."""
        acc = self.accuracy_pct
        return {"zone": self.zone, "selected": self.selected, "filter": self.filter, "items_raw": len(self.raw),
                "items_own": None if self.own is None else len(self.own),
                "items_other": None if self.own is None else len(self.other),
                "expected": None if self.reference is None else len(self.reference),
                "found": self.found, "missing": None if self.missing is None else len(self.missing),
                "accuracy_pct": None if acc is None else round(acc, 2)}


def zone_results(zones: Sequence[ZoneInput], references: Optional[Dict[str, FrozenSet[str]]] = None):
    """The result of each zone (see the module docstring for the rule). `references`: zone -> expected EPCs,
    overriding the site's `expected` lists (e.g. a simulated world's ground truth)."""
    out: List[ZoneResult] = []
    for z in zones:
        raw = frozenset(normalise_epc(e) or e for e in z.raw)
        kind = z.filter.kind
        if kind == FILTER_NONE:
            own, other = None, {}
        else:
            own = frozenset(e for e in raw if z.filter.belongs(e))
            other = {e: _owner(e, z, zones) for e in sorted(raw - own)}
        ref = (references or {}).get(z.zone, z.filter.expected)
        reference = missing = None
        if ref is not None and own is not None:
            reference = tuple(sorted(ref))
            missing = tuple(sorted(frozenset(ref) - own))
        out.append(ZoneResult(zone=z.zone, selected=z.selected, filter=kind, raw=tuple(sorted(raw)),
                              own=None if own is None else tuple(sorted(own)), other=other,
                              reference=reference, missing=missing))
    return out


def _owner(epc, here, zones):
    for z in zones:
        if z is not here and z.filter.belongs(epc):
            return z.zone
    return ""


# ---- the task database's record of a task's zones (written by task_manager, read by every tool)
SCHEMA = """
CREATE TABLE IF NOT EXISTS task_zones (
    task_id INTEGER NOT NULL, position INTEGER NOT NULL, zone TEXT NOT NULL, selected INTEGER NOT NULL,
    status TEXT, epcs TEXT NOT NULL, filter TEXT NOT NULL, PRIMARY KEY (task_id, position));
"""


def save_task_zones(db, task_id, rows):
    """Record the zones of a task: `rows` = [(zone, selected, status, epcs, filter_json)] in mission order.
    `db`: an sqlite3 connection (the caller holds its lock and transaction)."""
    db.execute("DELETE FROM task_zones WHERE task_id = ?", (task_id,))
    db.executemany("INSERT INTO task_zones (task_id, position, zone, selected, status, epcs, filter) "
                   "VALUES (?, ?, ?, ?, ?, ?, ?)",
                   [(task_id, i, zone, int(bool(selected)), status, json.dumps(sorted(set(epcs))), filt)
                    for i, (zone, selected, status, epcs, filt) in enumerate(rows)])


def load_task_zones(db, task_id):
    """The ZoneInputs of a task from its database, in mission order; [] when the task recorded none (a
    recognition, or a database older than the task_zones table)."""
    has_table = db.execute("SELECT name FROM sqlite_master WHERE type = 'table' AND name = 'task_zones'").fetchone()
    if not has_table:
        return []
    rows = db.execute("SELECT zone, selected, epcs, filter FROM task_zones WHERE task_id = ? ORDER BY position",
                      (task_id,)).fetchall()
    return [ZoneInput(zone=r[0], selected=bool(r[1]), raw=frozenset(json.loads(r[2])),
                      filter=ZoneFilter.from_json(r[3])) for r in rows]


def task_zone_results(db, task_id, references=None):
    return zone_results(load_task_zones(db, task_id), references)
