"""Reports a store acts on, per task (issue 18): the items found, the items missing, the items seen in the wrong
zone, as CSV files a spreadsheet opens and as one HTML page with its plots.

Built on inventory_assessment.zone_result (the numbers of every tool) from the task database's rows; plain
Python, no ROS. Dates are wall-clock UTC in ISO 8601: the task database keeps ROS time (sim time in a simulation)
and the task's wall-clock start (`tasks.wall_start`), so a time t of the task is the date wall_start + (t - start).

- items: one row per item found (the union of the zones' raw items): its SKU, the zone it belongs to (by the site's
  filter; empty when no zone claims it), the zones it was read from, first seen (date), count, best RSSI, pose;
- missing: one row per expected item of a zone not found among the zone's own items (the zone's expected list,
  i.e. the perpetual or previous inventory in site.yaml, or a reference given by the caller);
- wrong zone: one row per item of a zone (by the site's filter) that was read in another zone and not in its own
  zone: where it was seen, to fetch it back. An item read in its own zone and also from the next aisle through the
  rack is in its place and not listed.
"""
from __future__ import annotations

import csv
import datetime
import html
import io
import sqlite3
from typing import List, Optional

from inventory_assessment import zone_result
from inventory_assessment.epc import decode_epc

ITEM_COLUMNS = ("epc", "sku", "zone", "read_in_zones", "first_seen", "count", "best_rssi_dbm", "x_m", "y_m",
                "antenna")
MISSING_COLUMNS = ("zone", "epc", "sku", "against")
WRONG_ZONE_COLUMNS = ("epc", "sku", "belongs_to", "seen_in", "first_seen")
EXPORTS = {"items": ITEM_COLUMNS, "missing": MISSING_COLUMNS, "wrong_zone": WRONG_ZONE_COLUMNS}


def iso_date(task, t):
    """Wall-clock UTC date (ISO 8601, seconds) of time `t` [s] of the task (its ROS time); '' when unknown."""
    if t is None:
        return ""
    start, wall = task.get("start"), task.get("wall_start")
    when = t if wall is None or start is None else wall + (t - start)
    return datetime.datetime.fromtimestamp(when, tz=datetime.timezone.utc).replace(microsecond=0).isoformat()


def _sku(epc):
    try:
        return decode_epc(epc).sku
    except ValueError:
        return ""


class StoreReport:
    """The three lists of one task. `task`: its tasks row as a dict; `inventory`: its inventories rows as dicts;
    `results`: its ZoneResults (zone_result.task_zone_results)."""

    def __init__(self, task, inventory, results, previous=None):
        """`previous`: zone -> the own items of that zone in the previous inventory, the reference of a zone that
        has no expected list."""
        self.task, self.results = task, list(results)
        self._rows = {r["epc"]: r for r in inventory}
        self._previous = previous or {}

    @property
    def filtered(self):
        """False when no zone of the task has a filter: then no zone's stock is known, only what was read."""
        return any(r.own is not None for r in self.results)

    def _read_in(self):
        zones = {}
        for r in self.results:
            for epc in r.raw:
                zones.setdefault(epc, []).append(r.zone)
        return zones

    def _belongs(self):
        owner = {}
        for r in self.results:
            for epc in r.own or ():
                owner.setdefault(epc, r.zone)
            for epc, zone in r.other.items():
                if zone:
                    owner.setdefault(epc, zone)
        return owner

    def items(self) -> List[dict]:
        read_in, owner = self._read_in(), self._belongs()
        epcs = sorted(set(read_in) | set(self._rows))
        out = []
        for epc in epcs:
            row = self._rows.get(epc, {})
            out.append({"epc": epc, "sku": _sku(epc), "zone": owner.get(epc, ""),
                        "read_in_zones": " ".join(read_in.get(epc, [row.get("zone") or ""])).strip(),
                        "first_seen": iso_date(self.task, row.get("first_seen")), "count": row.get("count", ""),
                        "best_rssi_dbm": row.get("best_rssi", ""), "x_m": _num(row.get("x")), "y_m": _num(row.get("y")),
                        "antenna": row.get("antenna") or ""})
        return out

    def missing(self) -> List[dict]:
        """Against the zone's expected list, else against its previous inventory (`against` says which)."""
        out = []
        for r in self.results:
            if r.missing is not None:
                out += [{"zone": r.zone, "epc": e, "sku": _sku(e), "against": "expected"} for e in r.missing]
            elif r.own is not None and r.zone in self._previous:
                out += [{"zone": r.zone, "epc": e, "sku": _sku(e), "against": "previous inventory"}
                        for e in sorted(set(self._previous[r.zone]) - set(r.own))]
        return out

    def wrong_zone(self) -> List[dict]:
        read_in = self._read_in()
        task_zones = {r.zone for r in self.results}
        out = []
        for r in self.results:
            for epc, zone in r.other.items():
                if not zone or zone not in task_zones or zone in read_in.get(epc, ()):
                    continue   # no known zone, a zone this task did not go through, or read in its own zone too
                if out and out[-1]["epc"] == epc:
                    out[-1]["seen_in"] += f" {r.zone}"
                    continue
                out.append({"epc": epc, "sku": _sku(epc), "belongs_to": zone, "seen_in": r.zone,
                            "first_seen": iso_date(self.task, self._rows.get(epc, {}).get("first_seen"))})
        return out

    def rows(self, name):
        return {"items": self.items, "missing": self.missing, "wrong_zone": self.wrong_zone}[name]()

    def csv(self, name):
        """The export `name` (items, missing, wrong_zone) as CSV text: a header row, one row per item (UTF-8 when
        encoded; the caller writes it with a BOM-less utf-8 encoding, which every spreadsheet opens)."""
        out = io.StringIO()
        writer = csv.DictWriter(out, fieldnames=EXPORTS[name], lineterminator="\r\n")
        writer.writeheader()
        writer.writerows(self.rows(name))
        return out.getvalue()

    def html(self, export_links: Optional[dict] = None):
        """The report as one HTML page: per-zone table, the plots (inline SVG: no script, no external file), the
        lists. `export_links`: name -> URL of each CSV export, linked from the page."""
        t = self.task
        esc = html.escape
        zone_rows = "".join(
            "<tr>" + "".join(f"<td>{esc(str(v))}</td>" for v in (
                r.zone, "yes" if r.selected else "crossed", r.filter, len(r.raw),
                "—" if r.own is None else len(r.own), "—" if r.own is None else len(r.other),
                "—" if r.reference is None else len(r.reference), "—" if r.found is None else r.found,
                "—" if r.accuracy_pct is None else f"{r.accuracy_pct:.2f}")) + "</tr>" for r in self.results)
        notes = "".join(f"<p class=\"note\">{esc(r.zone)}: {esc(r.note)}</p>" for r in self.results if r.note)
        links = "".join(f'<li><a href="{esc(url)}">{esc(name)}.csv</a></li>'
                        for name, url in (export_links or {}).items())
        lists = "".join(self._html_list(name) for name in EXPORTS)
        return f"""<!doctype html><html lang="en"><head><meta charset="utf-8">
<title>Task {esc(str(t.get('id')))} report</title>
<style>body{{font-family:sans-serif;max-width:64em;margin:2em auto}}
td,th{{padding:.2em .6em;border-bottom:1px solid #ccc;text-align:left}}.note{{color:#8a4b00}}</style></head><body>
<h1>Task {esc(str(t.get('id')))}: {esc(str(t.get('type')))} {esc(str(t.get('status')))}</h1>
<p>Started {esc(iso_date(t, t.get('start')))}, ended {esc(iso_date(t, t.get('end')))} (UTC);
zones {esc(", ".join(r.zone for r in self.results))}.</p>
<h2 id="zones">Per zone</h2>
<table><tr><th>zone</th><th>inventoried</th><th>filter</th><th>read here</th><th>own items</th>
<th>other zones' items</th><th>expected</th><th>found</th><th>accuracy [%]</th></tr>{zone_rows}</table>
{notes}
{self._plots()}
<h2 id="exports">Exports (CSV)</h2><ul>{links}</ul>
{lists}
</body></html>"""

    def _html_list(self, name):
        rows = self.rows(name)
        title = {"items": "Items found", "missing": "Missing items", "wrong_zone": "Items seen in the wrong zone"}[name]
        if not rows:
            why = " (no zone of this task has an expected list or a previous inventory)" if name == "missing" and not (
                any(r.reference is not None for r in self.results) or self._previous) else ""
            return f'<h2 id="{name}">{title}</h2><p>None{why}.</p>'
        cols = EXPORTS[name]
        head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(str(r[c]))}</td>" for c in cols) + "</tr>" for r in rows)
        return f'<h2 id="{name}">{title} ({len(rows)})</h2><table><tr>{head}</tr>{body}</table>'

    def _plots(self):
        """Two inline SVG plots: items per zone (own / other zones') and accuracy per zone [%]."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = [r.zone for r in self.results]
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
        own = [len(r.own) if r.own is not None else 0 for r in self.results]
        other = [len(r.other) if r.own is not None else len(r.raw) for r in self.results]
        axes[0].bar(names, own, label="own items")
        axes[0].bar(names, other, bottom=own, label="other zones' items (or unfiltered reads)")
        axes[0].set_ylabel("items")
        axes[0].set_title("Items read per zone")
        axes[0].legend(fontsize=7)
        acc = [r.accuracy_pct for r in self.results]
        axes[1].bar(names, [a or 0.0 for a in acc])
        axes[1].set_ylim(0, 100.5)
        axes[1].set_ylabel("accuracy [%]")
        axes[1].set_title("Found of the expected items")
        fig.tight_layout()
        buf = io.StringIO()
        fig.savefig(buf, format="svg")
        plt.close(fig)
        svg = buf.getvalue()
        return '<h2 id="plots">Plots</h2><figure>' + svg[svg.index("<svg"):] + "</figure>"


def load(db, task_id):
    """The StoreReport of a task of a task database (an sqlite3 connection), or None when there is no such task.
    A zone without an expected list is compared with its previous inventory: its own items in the latest earlier
    task that inventoried it to the end."""
    db.row_factory = sqlite3.Row
    row = db.execute("SELECT * FROM tasks WHERE id = ?", (task_id,)).fetchone()
    if row is None:
        return None
    inventory = [dict(r) for r in db.execute("SELECT * FROM inventories WHERE task_id = ?", (task_id,))]
    results = zone_result.task_zone_results(db, task_id)
    previous = {}
    for r in results:
        if r.missing is None and r.own is not None:
            earlier = _previous_own(db, task_id, r.zone)
            if earlier is not None:
                previous[r.zone] = earlier
    return StoreReport(dict(row), inventory, results, previous)


def _previous_own(db, task_id, zone):
    rows = db.execute("SELECT task_id FROM task_zones WHERE task_id < ? AND zone = ? AND selected = 1 "
                      "AND status = 'SUCCEEDED' ORDER BY task_id DESC LIMIT 1", (task_id, zone)).fetchall()
    if not rows:
        return None
    for r in zone_result.task_zone_results(db, rows[0][0]):
        if r.zone == zone and r.own is not None:
            return frozenset(r.own)
    return None


def _num(v):
    return "" if v is None else f"{v:.3f}"
