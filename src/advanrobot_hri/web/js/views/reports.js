// Reports (thesis §4.4.2, Fig. 4.14): tasks history with columns that can be switched on and off, a task's
// details with its items-over-time curve, and the maps information (zones, map date, remapping suggestion).
import {drawCurve} from '../canvas.js';
import {fill, fmtDate, fmtDuration, h, notice, scrollHint} from '../dom.js';
import {isFailure, plainWords} from '../words.js';

const COLUMNS = [
  {key: 'id', label: 'Task', on: true},
  {key: 'type', label: 'Type', on: true, fmt: plainWords},
  {key: 'start_zone', label: 'Start zone', on: false},
  {key: 'zones', label: 'Zones', on: true, fmt: (v) => (Array.isArray(v) ? v.join(', ') : v ?? '')},
  {key: 'requested_by', label: 'Requested by', on: false},
  {key: 'started_at', label: 'Start', on: true, fmt: fmtDate},
  {key: 'ended_at', label: 'End', on: false, fmt: fmtDate},
  // a failed task says why in its status (its result), not only that it failed
  {key: 'status', label: 'Status', on: true,
    fmt: (v, row) => (isFailure(v) && row.result ? `${plainWords(v)}: ${row.result}` : plainWords(v) || '–')},
  {key: 'result', label: 'Result', on: false},
  {key: 'duration', label: 'Duration', on: true, fmt: fmtDuration},
  {key: 'distance', label: 'Distance', on: false, fmt: (v) => (v === null || v === undefined ? '–' : `${Number(v).toFixed(1)} m`)},
  {key: 'items', label: 'Items read', on: true},
];
const STORE_KEY = 'advanrobot_report_columns';
const PAGE = 50;

function visibleColumns() {
  try {
    const saved = JSON.parse(localStorage.getItem(STORE_KEY) || 'null');
    if (Array.isArray(saved)) return new Set(saved);
  } catch { /* default columns */ }
  return new Set(COLUMNS.filter((c) => c.on).map((c) => c.key));
}

function cell(col, row) {
  const v = row[col.key];
  return col.fmt ? col.fmt(v, row) : v === null || v === undefined ? '–' : String(v);
}

export function mount(app, root, [sub = 'tasks', id] = []) {
  const tabs = h('div.tabs', {}, h(`a${sub === 'tasks' || sub === 'task' ? '.active' : ''}`, {href: '#/reports/tasks'},
    'Tasks history'), h(`a${sub === 'maps' ? '.active' : ''}`, {href: '#/reports/maps'}, 'Maps information'));
  const body = h('div');
  fill(root, h('h2', {}, 'Reports'), tabs, body);
  if (sub === 'maps') maps(app, body);
  else if (sub === 'task' && id) task(app, body, id);
  else history(app, body);
  return null;
}

function history(app, body) {
  const shown = visibleColumns();
  const toggles = h('details.card', {}, h('summary', {}, 'Columns'), h('div.columns', {}, COLUMNS.map((c) =>
    h('label.inline', {}, h('input', {type: 'checkbox', checked: shown.has(c.key), dataset: {column: c.key},
      onchange: (e) => {
        if (e.target.checked) shown.add(c.key); else shown.delete(c.key);
        localStorage.setItem(STORE_KEY, JSON.stringify([...shown]));
        draw();
      }}), c.label))));
  const table = h('div.table-wrap');
  const more = h('div.row');
  const out = h('div', {'aria-live': 'polite'});
  let rows = [];
  const draw = () => {
    const cols = COLUMNS.filter((c) => shown.has(c.key));
    if (!rows.length) { fill(table, notice('info', 'No task in the history yet.')); return; }
    fill(table, h('table', {}, h('thead', {}, h('tr', {}, cols.map((c) => h('th', {scope: 'col'}, c.label)))),
      h('tbody', {}, rows.map((r) => h('tr.clickable', {dataset: {task: r.id}, tabindex: '0',
        onclick: () => { location.hash = `#/reports/task/${r.id}`; },
        onkeydown: (e) => { if (e.key === 'Enter') location.hash = `#/reports/task/${r.id}`; }},
      cols.map((c) => h('td', {}, cell(c, r))))))));
    scrollHint(table);
  };
  const load = async (offset) => {
    fill(out, notice('info', 'Loading…'));
    try {
      const page = await app.api.get(`/api/tasks?limit=${PAGE}&offset=${offset}`);
      rows = offset ? rows.concat(page) : page;
      fill(out);
      draw();
      fill(more, page.length === PAGE ? h('button', {type: 'button', onclick: () => load(offset + PAGE)},
        'Older tasks') : null);
    } catch (err) {
      fill(out, notice('error', `Could not load the history: ${err.message}`));
    }
  };
  fill(body, toggles, out, table, more,
    h('p.muted', {}, 'Choose the columns under Columns; tap a task for its details and items curve.'));
  load(0);
}

// the store's exports of the task (role-checked GET endpoints: the session cookie goes with the link)
const EXPORTS = [['report.html', 'Report (HTML with plots)'], ['export/items.csv', 'Items found (CSV)'],
  ['export/missing.csv', 'Missing items (CSV)'], ['export/wrong_zone.csv', 'Items seen in the wrong zone (CSV)']];

const ZONE_COLUMNS = [
  ['Zone', (z) => z.zone], ['Inventoried', (z) => (z.selected ? 'yes' : 'crossed')],
  ['Read here', (z) => z.items_raw], ['Own items', (z) => z.items_own],
  ['Other zones\' items', (z) => z.items_other], ['Expected', (z) => z.expected], ['Found', (z) => z.found],
  ['Missing', (z) => z.missing],
  ['Accuracy [%]', (z) => (z.accuracy_pct === null || z.accuracy_pct === undefined ? null : z.accuracy_pct.toFixed(2))],
];

// What each zone found (inventory_assessment.zone_result: the same numbers as every other tool); a zone without a
// site filter says so rather than showing its raw reads as its stock.
function zoneTable(t, byZone) {
  const rows = t.zone_results || [];
  if (!rows.length) {
    return byZone.length
      ? [h('p.muted', {}, 'Zone of each item\'s first sighting (task recorded before per-zone results).'),
        h('table', {}, h('tbody', {}, byZone.map(([z, n]) => h('tr', {}, h('td', {}, z), h('td', {}, String(n))))))]
      : h('p.muted', {}, 'No items recorded for this task.');
  }
  const wrap = h('div.table-wrap', {}, h('table', {},
    h('thead', {}, h('tr', {}, ZONE_COLUMNS.map(([label]) => h('th', {scope: 'col'}, label)))),
    h('tbody', {}, rows.map((z) => h('tr', {dataset: {zone: z.zone}},
      ZONE_COLUMNS.map(([, get]) => { const v = get(z); return h('td', {}, v === null || v === undefined ? '—' : String(v)); }))))));
  scrollHint(wrap);
  return [wrap,
  ...rows.filter((z) => z.note).map((z) => h('p.muted', {dataset: {note: z.zone}}, `${z.zone}: ${z.note}`))];
}

async function task(app, body, id) {
  fill(body, notice('info', `Loading task ${id}…`));
  if (!/^\d+$/.test(id)) { fill(body, notice('error', `"${id}" is not a task number.`)); return; }
  try {
    const t = await app.api.get(`/api/tasks/${id}`);
    const curve = h('canvas.curve', {'aria-label': 'items identified over time'});
    const byZone = Object.entries(t.items_by_zone || {});
    const failed = isFailure(t.status);
    const head = h('section.card', {dataset: {test: 'task-report'}}, h('h3', {}, `Task ${t.id}: ${plainWords(t.type)}`),
      h('dl.kv', {}, COLUMNS.filter((c) => c.key !== 'id').map((c) => [h('dt', {}, c.label),
        h('dd', {dataset: {field: c.key}}, cell(c, t))])));
    if (failed) {   // why it failed, and what to do: not a list of whatever was read before it stopped
      fill(body, head, h('section.card', {dataset: {test: 'failure-reason'}}, h('h3', {}, 'Why it failed'),
        notice('error', t.result || 'No reason was recorded for this task.'),
        h('p.muted', {}, 'Fix the cause, then run the task again; the Guidelines give the procedure for each ' +
          'problem.')), h('a', {href: '#/reports/tasks'}, '← Tasks history'));
      return;
    }
    fill(body, head,
    h('section.card', {dataset: {test: 'zone-results'}}, h('h3', {}, 'Items per zone'), zoneTable(t, byZone)),
    h('section.card', {dataset: {test: 'task-exports'}}, h('h3', {}, 'Exports'), h('ul', {}, EXPORTS.map(([name, label]) =>
      h('li', {}, h('a', {href: `/api/tasks/${t.id}/${name}`, download: name === 'report.html' ? null : ''}, label))))),
    h('section.card', {}, h('h3', {}, 'Items identified over time'), curve),
    h('a', {href: '#/reports/tasks'}, '← Tasks history'));
    drawCurve(curve, t.curve || [], {xLabel: 'time since start [s]', yLabel: 'items'});
  } catch (err) {
    fill(body, notice('error', `Could not load task ${id}: ${err.message}`), h('a', {href: '#/reports/tasks'},
      '← Tasks history'));
  }
}

async function maps(app, body) {
  fill(body, notice('info', 'Loading the site…'));
  try {
    const site = await app.api.get('/api/site');
    const zones = site.zones || [];
    fill(body, h('section.card', {}, h('h3', {}, `Site ${site.site || ''}`),
      zones.length ? h('div.table-wrap', {}, h('table', {}, h('thead', {}, h('tr', {},
        ['Zone', 'Map date', 'Remapping', 'Last mission'].map((t) => h('th', {scope: 'col'}, t)))),
      h('tbody', {}, zones.map((z) => h('tr', {dataset: {zone: z.name}}, h('td', {}, z.name),
        h('td', {}, z.mapped ? fmtDate(z.mapped_at) : h('span.badge.warn', {}, 'not mapped: run a recognition')),
        h('td', {}, z.remap_suggested ? h('span.badge.bad', {title: z.remap_reason || ''},
          `suggested${z.remap_reason ? `: ${z.remap_reason}` : ''}`) : h('span.badge.ok', {}, 'not needed')),
        h('td', {}, lastMission(z.last_mission))))))) : notice('warn', 'The site has no zones.')),
    h('p.muted', {}, 'A remapping is suggested when a mission found the zone much changed (e.g. many ' +
      'waypoints skipped): run its Recognition again.'));
  } catch (err) {
    fill(body, notice('error', `Could not load the maps information: ${err.message}`));
  }
}

function lastMission(m) {
  if (!m) return '–';
  if (typeof m !== 'object') return String(m);
  const parts = [m.status, m.items !== undefined ? `${m.items} items` : null, m.date || m.at ? fmtDate(m.date || m.at)
    : null, Array.isArray(m.pair) ? `thresholds (${m.pair[0]}, ${m.pair[1]}) chosen by the zone's tuning` : null]
    .filter(Boolean);
  return parts.join(' · ') || JSON.stringify(m);
}
