// Inventory (thesis §4.4.1 "Inventory", Fig. 4.13): detect the zone, confirm it, choose the zones, check the
// emergency stop, start; then the progress in two blocks, Mission and Current area, and the items-over-time curve.
import {drawCurve, MapView} from '../canvas.js';
import {fill, fmtDuration, h, notice} from '../dom.js';
import {GuidePanel} from '../guide.js';
import {TaskType} from '../task.js';
import * as validate from '../validate.js';
import {busyNotice, EstopCheck, ZoneDetector} from '../widgets.js';
import {isFailure, plainWords} from '../words.js';

const STEPS = [
  {title: 'Place the robot in front of a zone\'s QR code', hint: 'Put the robot so its camera faces the QR code at ' +
    'the start of the zone, then press Detect zone.'},
  {title: 'Detect zone and check it is the intended one', hint: 'Check the detected zone is where the robot stands; ' +
    'press Yes to confirm, or move the robot and detect again.'},
  {title: 'Select the zones to inventory', hint: 'Tick the zones to inventory. Unticked zones are only crossed.'},
  {title: 'Check the emergency stop is released', hint: 'The red button on the robot must be released (pulled up).'},
  {title: 'Press Start', hint: 'The robot then works on its own. Stay nearby and keep the way clear.'},
  {title: 'Follow the progress', hint: 'The Mission block shows the whole run, Current area the zone being done. ' +
    'Press Stop to cancel: items found so far are kept.'},
];

export function mount(app, root) {
  const guide = new GuidePanel(app, 'inventory', STEPS);
  const work = h('div');
  fill(root, h('h2', {}, 'Inventory'), h('div.layout', {}, work, guide.el));
  let startZone = null;
  const cleanups = [];

  const renderSetup = () => {
    const zonesBox = h('section.card.zone-choice', {hidden: true}, h('h3', {}, 'Zones of this mission'), h('div'));
    const startOut = h('div', {'aria-live': 'polite'});
    const startBtn = h('button.primary', {type: 'button', disabled: true, dataset: {test: 'start-inventory'}}, 'Start');
    let zoneInputs = [];
    const estop = new EstopCheck(app, () => refresh());
    cleanups.push(() => estop.close());
    const selected = () => zoneInputs.filter((i) => i.checked).map((i) => i.value);
    const refresh = () => {
      if (!startZone) { guide.set(detector.zone ? 1 : 0); startBtn.disabled = true; return; }
      const sel = selected();
      if (!sel.length) { guide.set(2); startBtn.disabled = true; return; }
      if (!estop.clear) {
        guide.set(3, app.status.estop === true ? 'The emergency stop is pressed.' : 'Waiting for the e-stop state.');
        startBtn.disabled = true;
        return;
      }
      guide.set(4);
      startBtn.disabled = false;
    };
    const detector = new ZoneDetector(app, {
      onDetected: () => refresh(),
      onReset: () => { startZone = null; zonesBox.hidden = true; refresh(); },
      onConfirmed: async (zone) => {
        startZone = zone;
        try {
          const zones = validate.zonesFrom(await app.siteZones(), zone);
          zoneInputs = zones.map((z) => h('input', {type: 'checkbox', value: z.name, checked: z.mapped,
            disabled: !z.mapped, onchange: () => refresh()}));
          fill(zonesBox.lastChild,
            zones.length ? zones.map((z, i) => h('label.inline', {}, zoneInputs[i], z.name,
              z.mapped ? '' : h('span.badge.warn', {}, 'not mapped: run a recognition first'))) :
              notice('error', `Zone ${zone} is not in the site's zone list; reload the page or check the site.`),
            h('p.muted', {}, 'The mission goes forward from the start zone, zone after zone.'));
        } catch (err) {
          fill(zonesBox.lastChild, notice('error', `Could not read the site's zones: ${err.message}`));
        }
        zonesBox.hidden = false;
        refresh();
      },
    });
    cleanups.push(() => detector.close());   // the guided drive's pad stops and unadvertises
    startBtn.addEventListener('click', () => {
      const v = validate.inventoryZones(selected(), app.status.site && app.status.site.zones);
      if (!v.ok) { fill(startOut, notice('error', v.error)); return; }
      if (!estop.clear) { fill(startOut, notice('error', 'Release the emergency stop first.')); return; }
      try {
        app.startTask(TaskType.INVENTORY, {start_zone: startZone, zones: v.value});
        render();
      } catch (err) {
        fill(startOut, notice('error', `Not started: ${err.message}`));
      }
    });
    fill(work, detector.el, zonesBox, estop.el, h('section.card', {}, startBtn, startOut));
    refresh();
  };

  const renderProgress = () => {
    const missionBlock = h('section.card.mission-block', {}, h('h3', {}, 'Mission'), h('div'));
    const areaBlock = h('section.card.area-block', {}, h('h3', {}, 'Current area'), h('div'));
    const curve = h('canvas.curve', {'aria-label': 'items identified over time'});
    const out = h('div', {'aria-live': 'polite'});
    const stopBtn = h('button.danger', {type: 'button', onclick: () => {
      try { app.tasks.cancel(); fill(out, notice('info', 'Stopping… the items found so far are kept.')); } catch (err) {
        fill(out, notice('error', err.message));
      }
    }}, 'Stop the inventory');
    // where the robot is: the zone's map (the mission manager switches /map per zone) and the robot's pose
    const mapCanvas = h('canvas.map', {'aria-label': 'map of the current zone'});
    const map = new MapView(mapCanvas);
    const subs = [
      app.ros.subscribe('/map', 'nav_msgs/OccupancyGrid', (m) => map.setGrid(m),
        {compression: 'png', throttle_rate: 2000, queue_length: 1}),
      app.ros.subscribe('/amcl_pose', 'geometry_msgs/PoseWithCovarianceStamped', (m) => map.setPose(m),
        {throttle_rate: 500, queue_length: 1}),
    ];
    cleanups.push(() => subs.forEach((sub) => sub.unsubscribe()));
    fill(work, h('div.blocks', {}, missionBlock, areaBlock),
      h('section.card', {}, h('h3', {}, 'Items identified over time'), curve),
      h('section.card', {}, h('h3', {}, 'Where the robot is'), mapCanvas), h('section.card', {}, stopBtn, out));
    map.draw();
    const update = () => {
      const run = app.tasks.current;
      if (!run) return;
      const fb = run.feedback;
      const items = run.result ? run.result.items : fb ? fb.items : 0;
      const elapsed = run.result ? run.result.duration : run.elapsed ?? (Date.now() - run.startedAt) / 1000;
      fill(missionBlock.lastChild, h('div.big-number', {dataset: {test: 'items'}}, String(items)),
        h('div.muted', {}, 'items read (other zones\' shelves included: each zone\'s own items are in the report)'),
        h('progress', {max: '1', value: String(run.result ? 1 : fb ? fb.progress : 0)}),
        h('dl.kv', {}, h('dt', {}, 'Zones'), h('dd', {}, run.zones.join(', ')),
          h('dt', {}, 'Started in'), h('dd', {}, run.start_zone),
          h('dt', {}, 'Duration'), h('dd', {}, fmtDuration(elapsed)),
          h('dt', {}, 'Status'), h('dd', {dataset: {test: 'mission-status'}},
            plainWords(run.result ? run.result.outcome : fb ? fb.message || fb.state : run.status))));
      const m = run.mission;
      if (m && map.label !== m.zone) { map.label = m.zone; map.draw(); }
      fill(areaBlock.lastChild, m ? h('dl.kv', {},
        h('dt', {}, 'Zone'), h('dd', {dataset: {test: 'current-zone'}}, `${m.zone} (${m.zone_index + 1} of ${m.zone_count})`),
        h('dt', {}, 'Doing'), h('dd', {}, m.selected ? 'inventory' : 'crossing (not selected)'),
        h('dt', {}, 'Items first read here'), h('dd', {}, String(m.zone_items)),
        h('dt', {}, 'Waypoints'), h('dd', {}, `${m.waypoints_done} of ${m.waypoints_total}`),
        h('dt', {}, 'Now'), h('dd', {dataset: {test: 'stage'}}, plainWords(m.stage))) : h('p.muted', {}, 'Waiting for the first zone…'));
      drawCurve(curve, run.curve, {xLabel: 'time since start [s]', yLabel: 'items'});
      if (run.result) {
        const r = run.result;
        const good = r.outcome === 'SUCCEEDED';
        const failed = isFailure(r.outcome);
        fill(out, notice(good ? 'ok' : failed ? 'error' : 'warn', failed
          ? `The inventory failed: ${r.message || 'no reason was recorded'}`
          : `Inventory ${plainWords(r.outcome)}${r.message ? `: ${r.message}` : ''}`),
          failed ? h('p', {dataset: {test: 'failure-hint'}}, 'Fix the cause above, then start the inventory again; ' +
            'the Guidelines give the procedure for each problem.')
            : h('p', {}, `${r.items} items read in ${fmtDuration(r.duration)}, ${Number(r.distance).toFixed(1)} m ` +
            'travelled; the report gives each zone\'s own items and the other zones\' items read from it.'),
          h('div.row', {},
            r.task_id ? h('a', {href: `#/reports/task/${r.task_id}`, dataset: {test: 'open-report'}},
              'Open the report') : null,
            h('button', {type: 'button', onclick: () => { app.tasks.clear(); render(); }}, 'New inventory')));
        stopBtn.hidden = true;
        guide.set(5, 'The inventory has ended.');
      } else {
        guide.set(5);
      }
    };
    app.tasks.addEventListener('update', update);
    cleanups.push(() => app.tasks.removeEventListener('update', update));
    update();
  };

  const render = () => {
    while (cleanups.length) cleanups.pop()();
    const run = app.tasks.current;
    if (run && run.type === TaskType.INVENTORY) renderProgress();
    else if (app.tasks.running) {
      fill(work, busyNotice(app));
    } else {
      const task = app.status.summary && app.status.summary.task;
      renderSetup();
      if (task && task.state !== 'IDLE') {
        work.prepend(notice('warn', `The robot is busy with a ${plainWords(task.task_type)} task (${plainWords(task.message)}); ` +
          'a new task will be refused until it ends.'));
      }
    }
  };
  render();
  return () => { while (cleanups.length) cleanups.pop()(); };
}
