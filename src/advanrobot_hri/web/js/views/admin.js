// Administration (thesis §4.4.3, Fig. 4.15): admin only. Manual inventory, teleoperation with the live camera,
// halt, reboot, the weekly inventory scheduler, operation parameters, Wi-Fi, diagnostics.
import {drawImage} from '../canvas.js';
import {fill, h, notice} from '../dom.js';
import {GuidePanel} from '../guide.js';
import {TaskType} from '../task.js';
import * as validate from '../validate.js';
import {busyNotice, ControlPad, EstopCheck, ZoneDetector} from '../widgets.js';
import {plainWords} from '../words.js';

const SECTIONS = [
  ['manual', 'Manual inventory'], ['teleop', 'Teleoperation'], ['power', 'Halt / Reboot'],
  ['schedule', 'Inventory scheduler'], ['operation', 'Operation parameters'], ['wifi', 'Wi-Fi'],
  ['diagnostics', 'Diagnostics'],
];
const WEEKDAYS = ['Monday', 'Tuesday', 'Wednesday', 'Thursday', 'Friday', 'Saturday', 'Sunday'];

export function mount(app, root, [sub = ''] = []) {
  if (app.session.role !== 'admin') {
    fill(root, h('h2', {}, 'Administration'), h('div', {dataset: {test: 'admin-refused'}},
      notice('error', `Administration needs an administrator account; you are logged in as ` +
        `${app.session.username} (${app.session.role}). Ask an administrator, or log out and log in as one.`)),
    h('a', {href: '#/home'}, '← Home'));
    return null;
  }
  const body = h('div');
  fill(root, h('h2', {}, 'Administration'), h('div.tabs', {}, SECTIONS.map(([key, label]) =>
    h(`a${key === sub ? '.active' : ''}`, {href: `#/admin/${key}`}, label))), body);
  const section = {manual, teleop, power, schedule, operation, wifi, diagnostics}[sub];
  if (!section) {
    fill(body, h('p.muted', {}, 'Choose a tool above. These controls are for trained staff: the robot can be ' +
      'driven by hand, powered off and reconfigured here.'));
    return null;
  }
  return section(app, body) || null;
}

// ---------------------------------------------------------------------------------- shared pieces
function fieldErrors(form, errors) {
  for (const el of form.querySelectorAll('.field-error')) el.remove();
  for (const el of form.querySelectorAll('[aria-invalid]')) el.removeAttribute('aria-invalid');
  for (const [name, text] of Object.entries(errors || {})) {
    const input = form.querySelector(`[name="${name}"]`);
    const msg = h('p.field-error', {id: `err-${name}`}, text);
    if (input) {
      input.setAttribute('aria-invalid', 'true');
      input.setAttribute('aria-describedby', msg.id);
      (input.closest('.zone-list') || input).after(msg);
    } else {
      form.append(msg);
    }
  }
}

/** A camera canvas fed by /camera/color/image_raw at 1 Hz: a raw 640x480 frame is about 1.2 MB as rosbridge JSON. */
function camera(app) {
  const canvas = h('canvas.camera', {'aria-label': 'live camera'});
  const state = h('p.muted', {}, 'Waiting for the camera…');
  const sub = app.ros.subscribe('/camera/color/image_raw', 'sensor_msgs/Image', (m) => {
    fill(state, drawImage(canvas, m) ? `Camera ${m.width}×${m.height}` : `Unsupported image encoding ${m.encoding}`);
  }, {throttle_rate: 1000, queue_length: 1});
  return {el: h('section.card', {}, h('h3', {}, 'Camera'), canvas, state), close: () => sub.unsubscribe()};
}

/** A driven task (manual inventory, teleoperation): start, pad + camera, items, stop. */
function drivenTask(app, body, {type, title, needsZone, steps}) {
  const guide = new GuidePanel(app, type === TaskType.TELEOP ? 'teleop' : 'manual_inventory', steps);
  const work = h('div');
  fill(body, h('div.layout', {}, work, guide.el));
  const cleanups = [];
  const flush = () => { while (cleanups.length) cleanups.pop()(); };
  const render = () => {
    flush();
    const run = app.tasks.current;
    if (run && run.type === type) {
      const cam = camera(app);
      const pad = new ControlPad(app);
      cleanups.push(() => cam.close(), () => pad.close());
      const info = h('div', {'aria-live': 'polite'});
      const stop = h('button.danger', {type: 'button', onclick: () => {
        try { app.tasks.cancel(); } catch (err) { fill(info, notice('error', err.message)); }
      }}, `Stop ${title.toLowerCase()}`);
      const update = () => {
        const r = app.tasks.current;
        if (!r || r.type !== type) return;
        if (r.result) {
          fill(info, notice(r.result.outcome === 'SUCCEEDED' ? 'ok' : 'warn',
            `${title} ${r.result.outcome.toLowerCase()}: ${r.result.message}`),
          h('button', {type: 'button', onclick: () => { app.tasks.clear(); render(); }}, 'Done'));
          stop.hidden = true;
          pad.release();
          guide.set(steps.length - 1, 'Ended.');
        } else {
          fill(info, h('p', {}, `${plainWords(r.feedback ? r.feedback.message || r.feedback.state : r.status)}` +
            (type === TaskType.MANUAL_INVENTORY ? ` · ${r.feedback ? r.feedback.items : 0} items` : '')));
          guide.set(steps.length - 1);
        }
      };
      app.tasks.addEventListener('update', update);
      cleanups.push(() => app.tasks.removeEventListener('update', update));
      fill(work, cam.el, pad.el, h('section.card', {}, info, stop));
      update();
      return;
    }
    if (app.tasks.running) { fill(work, busyNotice(app)); return; }
    let zone = null;
    const out = h('div', {'aria-live': 'polite'});
    const estop = new EstopCheck(app, () => refresh());
    cleanups.push(() => estop.close());
    const startBtn = h('button.primary', {type: 'button', disabled: true, onclick: () => {
      try {
        app.startTask(type, needsZone ? {start_zone: zone, zones: [zone]} : {});
        render();
      } catch (err) { fill(out, notice('error', `Not started: ${err.message}`)); }
    }}, `Start ${title.toLowerCase()}`);
    const detector = needsZone ? new ZoneDetector(app, {onDetected: () => refresh(),
      onReset: () => { zone = null; refresh(); }, onConfirmed: (z) => { zone = z; refresh(); }}) : null;
    if (detector) cleanups.push(() => detector.close());
    const refresh = () => {
      const zoneOk = !needsZone || zone;
      startBtn.disabled = !(zoneOk && estop.clear);
      guide.set(needsZone ? (!zone ? (detector.zone ? 1 : 0) : !estop.clear ? 2 : 3) : (!estop.clear ? 0 : 1));
    };
    fill(work, detector ? detector.el : null, estop.el, h('section.card', {}, startBtn, out));
    refresh();
  };
  render();
  return flush;
}

// ------------------------------------------------------------------------------------------ tools
function manual(app, body) {
  return drivenTask(app, body, {type: TaskType.MANUAL_INVENTORY, title: 'Manual inventory', needsZone: true, steps: [
    {title: 'Place the robot in front of a zone\'s QR code', hint: 'Face the zone\'s start code, then Detect zone.'},
    {title: 'Confirm the zone', hint: 'Press Yes if the detected zone is where the robot stands.'},
    {title: 'Check the emergency stop', hint: 'The red button must be released.'},
    {title: 'Start', hint: 'RFID is recorded while you drive.'},
    {title: 'Drive along the shelves, then Stop', hint: 'Use the pad and the camera; Stop ends the inventory and ' +
      'keeps its items.'}]});
}

function teleop(app, body) {
  return drivenTask(app, body, {type: TaskType.TELEOP, title: 'Teleoperation', needsZone: false, steps: [
    {title: 'Check the emergency stop', hint: 'The red button must be released.'},
    {title: 'Start', hint: 'Nothing is recorded during teleoperation.'},
    {title: 'Drive with the pad, watching the camera; Stop at the end', hint: 'Keep people clear of the robot.'}]});
}

function power(app, body) {
  const out = h('div', {'aria-live': 'polite'});
  const make = (type, word, text) => {
    const input = h('input', {name: `confirm-${word}`, autocomplete: 'off', placeholder: word});
    return h('form.card', {novalidate: true, onsubmit: (e) => {
      e.preventDefault();
      if (input.value.trim().toUpperCase() !== word) {
        fieldErrors(e.target, {[`confirm-${word}`]: `Type ${word} to confirm; nothing was sent.`});
        return;
      }
      fieldErrors(e.target, {});
      try {
        app.startTask(type, {});
        fill(out, notice('info', `${word} requested; the robot answers when done.`));
        const onUpdate = () => {
          const r = app.tasks.current;
          if (r && r.type === type && r.result) {
            fill(out, notice(r.result.outcome === 'SUCCEEDED' ? 'ok' : 'warn', `${word}: ${r.result.outcome} — ` +
              `${r.result.message}`));
            app.tasks.removeEventListener('update', onUpdate);
            app.tasks.clear();
          }
        };
        app.tasks.addEventListener('update', onUpdate);
      } catch (err) {
        fill(out, notice('error', `${word} not sent: ${err.message}`));
      }
      input.value = '';
    }}, h('h3', {}, word === 'HALT' ? 'Halt' : 'Reboot'), h('p', {}, text),
    h('label', {for: `confirm-${word}`}, `Type ${word} to confirm`), input,
    h('button.danger', {type: 'submit'}, word === 'HALT' ? 'Switch off the robot' : 'Reboot the robot'));
  };
  fill(body, make(TaskType.HALT, 'HALT', 'Switches the robot\'s computer off. Someone must press the power button ' +
    'to start it again.'), make(TaskType.REBOOT, 'REBOOT', 'Restarts the robot\'s computer; the page reconnects ' +
    'by itself when it is back.'), out);
}

function schedule(app, body) {
  const list = h('div');
  const out = h('div', {'aria-live': 'polite'});
  const form = h('form.card', {novalidate: true});
  const load = async () => {
    try {
      const [rows, zones] = await Promise.all([app.api.get('/api/schedules'), app.siteZones()]);
      const zoneName = (z) => z;
      fill(list, rows.length ? h('div.table-wrap', {}, h('table', {}, h('thead', {}, h('tr', {},
        ['Day', 'Time', 'Start zone', 'Zones', 'Enabled', 'Source', ''].map((t) => h('th', {}, t)))),
      h('tbody', {}, rows.map((r) => h('tr', {dataset: {schedule: r.id}}, h('td', {}, WEEKDAYS[r.weekday] ?? r.weekday),
        h('td', {}, r.time), h('td', {}, r.start_zone), h('td', {}, (r.zones || []).map(zoneName).join(', ')),
        h('td', {}, r.enabled ? 'yes' : 'no'), h('td', {}, r.source || ''),
        h('td', {}, r.source === 'hri' || !r.source ? h('button', {type: 'button', onclick: async () => {
          try { await app.api.del(`/api/schedules/${r.id}`); fill(out, notice('ok', 'Deleted.')); load(); } catch (err) {
            fill(out, notice('error', `Not deleted: ${err.message}`));
          }
        }}, 'Delete') : '')))))) : h('p.muted', {}, 'No inventory scheduled.'));
      buildForm(zones);
    } catch (err) {
      fill(list, notice('error', `Could not load the schedule: ${err.message}`));
    }
  };
  const buildForm = (zones) => {
    const names = zones.map((z) => z.name);
    const checks = names.map((n) => h('input', {type: 'checkbox', name: 'zones', value: n}));
    fill(form, h('h3', {}, 'Add a weekly inventory'),
      h('label', {for: 's-weekday'}, 'Day'), h('select', {id: 's-weekday', name: 'weekday'},
        WEEKDAYS.map((d, i) => h('option', {value: String(i)}, d))),
      h('label', {for: 's-time'}, 'Time (HH:MM, the robot\'s clock)'),
      h('input', {id: 's-time', name: 'time', placeholder: '06:30', inputmode: 'numeric'}),
      h('label', {for: 's-start'}, 'Start zone (where the robot will stand)'),
      h('select', {id: 's-start', name: 'start_zone'}, h('option', {value: ''}, '— choose —'),
        names.map((n) => h('option', {value: n}, n))),
      h('label', {}, 'Zones to inventory'), h('div.zone-list', {}, names.map((n, i) => h('label.inline', {}, checks[i], n))),
      h('label.inline', {}, h('input', {type: 'checkbox', name: 'enabled', checked: true}), 'enabled'),
      h('div', {}, h('button.primary', {type: 'submit'}, 'Add')));
    form.onsubmit = async (e) => {
      e.preventDefault();
      const v = validate.schedule({weekday: form.weekday.value, time: form.time.value, start_zone: form.start_zone.value,
        zones: checks.filter((c) => c.checked).map((c) => c.value), enabled: form.enabled.checked}, zones);
      fieldErrors(form, v.ok ? {} : v.errors);
      if (!v.ok) return;
      try {
        await app.api.post('/api/schedules', v.value);
        fill(out, notice('ok', `Scheduled every ${WEEKDAYS[v.value.weekday]} at ${v.value.time}.`));
        load();
      } catch (err) {
        fill(out, notice('error', `Not saved: ${err.message}`));
      }
    };
  };
  fill(body, h('section.card', {}, h('h3', {}, 'Weekly inventories'), list), form, out,
    h('p.muted', {}, 'Large stores: spread the zones over the week when one battery charge or shift is not enough.'));
  load();
}

function operation(app, body) {
  const out = h('div', {'aria-live': 'polite'});
  const form = h('form.card', {novalidate: true}, notice('info', 'Loading…'));
  fill(body, form, out);
  app.api.get('/api/settings/operation').then((s) => {
    const num = (name, label, value, hint) => [h('label', {for: `o-${name}`}, label),
      h('input', {id: `o-${name}`, name, value: String(value ?? ''), inputmode: 'decimal'}), h('p.muted', {}, hint)];
    fill(form, h('h3', {}, 'Operation parameters'),
      h('label', {for: 'o-configuration'}, 'How the robot reacts to new items (RFID-driven navigation)'),
      h('select', {id: 'o-configuration', name: 'configuration'},
        [['A', 'A: off, navigation never interrupted'], ['B', 'B: stop while new items appear'],
          ['C', 'C: stop and twist while new items appear']].map(([v, t]) =>
          h('option', {value: v, selected: s.configuration === v}, t))),
      num('th_twist', 'Twist threshold [items/s]', s.th_twist, 'Above this rate of new items the robot stops.'),
      num('th_journey', 'Journey threshold [items/s]', s.th_journey, 'Below this rate it goes on; below the twist one.'),
      num('low_battery_fraction', 'Low battery level (0.05 to 0.9)', s.low_battery_fraction,
        'Below it tasks stop, e.g. 0.2 for 20 %.'),
      h('button.primary', {type: 'submit'}, 'Save'));
    form.onsubmit = async (e) => {
      e.preventDefault();
      const v = validate.operationSettings({configuration: form.configuration.value, th_twist: form.th_twist.value,
        th_journey: form.th_journey.value, low_battery_fraction: form.low_battery_fraction.value});
      fieldErrors(form, v.ok ? {} : v.errors);
      if (!v.ok) return;
      try {
        const r = await app.api.put('/api/settings/operation', v.value);
        fill(out, notice(r && r.applied === false ? 'warn' : 'ok', r && r.applied === false
          ? `Saved; not applied to the running navigation yet: ${r.note || 'applied at the next start'}.`
          : `Saved and applied.${r && r.note ? ` ${r.note}` : ''}`));
      } catch (err) {
        fill(out, notice('error', `Not saved: ${err.message}`));
      }
    };
  }).catch((err) => fill(form, notice('error', `Could not load the parameters: ${err.message}`)));
}

function wifi(app, body) {
  const out = h('div', {'aria-live': 'polite'});
  const form = h('form.card', {novalidate: true}, notice('info', 'Loading…'));
  fill(body, form, out);
  app.api.get('/api/settings/wifi').then((s) => {
    const security = h('select', {id: 'w-security', name: 'security'},
      [['wpa2', 'WPA2 (password)'], ['open', 'Open (no password)']].map(([v, t]) =>
        h('option', {value: v, selected: (s.security || 'wpa2') === v}, t)));
    fill(form, h('h3', {}, 'Wi-Fi of the robot'),
      h('label', {for: 'w-ssid'}, 'Network name (SSID)'), h('input', {id: 'w-ssid', name: 'ssid', value: s.ssid || ''}),
      h('label', {for: 'w-security'}, 'Security'), security,
      h('label', {for: 'w-password'}, 'Password'),
      h('input', {id: 'w-password', name: 'password', type: 'password', autocomplete: 'new-password',
        placeholder: s.has_password ? 'stored; leave empty to keep it' : ''}),
      h('p.muted', {}, 'The robot joins this network at its next start; the password is never shown again.'),
      h('button.primary', {type: 'submit'}, 'Save'));
    form.onsubmit = async (e) => {
      e.preventDefault();
      const v = validate.wifiSettings({ssid: form.ssid.value, security: form.security.value,
        password: form.password.value}, {hasStoredPassword: Boolean(s.has_password)});
      fieldErrors(form, v.ok ? {} : v.errors);
      if (!v.ok) return;
      try {
        await app.api.put('/api/settings/wifi', v.value);
        form.password.value = '';
        fill(out, notice('ok', `Saved: the robot will join ${v.value.ssid}.`));
      } catch (err) {
        fill(out, notice('error', `Not saved: ${err.message}`));
      }
    };
  }).catch((err) => fill(form, notice('error', `Could not load the Wi-Fi settings: ${err.message}`)));
}

function diagnostics(app, body) {
  const table = h('div');
  const load = async () => {
    fill(table, notice('info', 'Loading…'));
    try {
      const d = await app.api.get('/api/diagnostics');
      // {"server": the HRI server's own counters, "status": {name: {level, message, hardware_id, values}}}
      const status = d && typeof d.status === 'object' ? d.status : d;
      const rows = Array.isArray(status) ? status : Object.entries(status || {}).map(([name, v]) => ({name, ...v}));
      const srv = d && d.server;
      const level = (l) => ({0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}[l] ?? String(l));
      fill(table, srv ? h('p.muted', {}, `Interface server: ${srv.clients} connected page(s), ${srv.sessions} ` +
        `session(s), ${srv.dropped} message(s) dropped for slow links.`) : null,
      rows.length ? h('div.table-wrap', {}, h('table', {}, h('thead', {}, h('tr', {},
        ['Part', 'Level', 'Message', 'Hardware'].map((t) => h('th', {}, t)))),
      h('tbody', {}, rows.map((r) => {
        const lv = level(r.level);
        return h('tr', {}, h('td', {}, r.name), h('td', {}, h(`span.badge.${lv === 'OK' ? 'ok' : lv === 'WARN' ? 'warn'
          : 'bad'}`, {}, lv)), h('td', {}, r.message || ''), h('td', {}, r.hardware_id || ''));
      })))) : notice('warn', 'No diagnostics received from the robot yet.'));
    } catch (err) {
      fill(table, notice('error', `Could not load the diagnostics: ${err.message}`));
    }
  };
  fill(body, h('section.card', {}, h('h3', {}, 'Diagnostics'),
    h('p.muted', {}, 'Status of every part that reports on /diagnostics, for first-level troubleshooting.'),
    h('button', {type: 'button', onclick: load}, 'Refresh'), table));
  load();
}
