// Recognition (thesis §4.4.1 "Recognition", Fig. 4.12): detect the zone, start, drive with the pad while the map
// and the interest points (linked by lines) grow, then at the next zone's QR code finish or go on.
import {MapView} from '../canvas.js';
import {fill, fmtDuration, h, notice} from '../dom.js';
import {GuidePanel} from '../guide.js';
import {TaskType} from '../task.js';
import {busyNotice, ControlPad, EstopCheck, ZoneDetector} from '../widgets.js';

const STEPS = [
  {title: 'Place the robot in front of a zone\'s QR code', hint: 'Put the robot so its camera faces the QR code at ' +
    'the start of the zone, inside the red mark, then press Detect zone.'},
  {title: 'Detect zone and check it is the intended one', hint: 'Press Yes if the detected zone is where the robot ' +
    'stands; otherwise move the robot and detect again.'},
  {title: 'Check the emergency stop is released', hint: 'The red button on the robot must be released.'},
  {title: 'Press Start', hint: 'The robot starts mapping the zone.'},
  {title: 'Drive the robot with the pad', hint: 'Drive along the path you would walk when taking stock by hand. ' +
    'The map and the blue interest points show what is recorded: cover every shelf.'},
  {title: 'Bring the robot in front of the next zone\'s QR code', hint: 'The zone ends by itself when the robot ' +
    'sees the next zone\'s code. Use Detect next zone to check; press Finish if there is no next zone.'},
  {title: 'Finish, or go on with the next zone', hint: 'Finish to end here, or Go on to map the next zone from ' +
    'where the robot stands.'},
];

const STAGE_TEXT = {WAITING_START: 'waiting to start', MAPPING: 'mapping', SAVING: 'saving the map'};

export function mount(app, root) {
  const guide = new GuidePanel(app, 'recognition', STEPS);
  const work = h('div');
  fill(root, h('h2', {}, 'Recognition'), h('div.layout', {}, work, guide.el));
  const cleanups = [];
  const flush = () => { while (cleanups.length) cleanups.pop()(); };

  const start = (zone, out) => {
    try {
      app.startTask(TaskType.RECOGNITION, {start_zone: zone, zones: [zone]});
      render();
    } catch (err) {
      fill(out, notice('error', `Not started: ${err.message}`));
    }
  };

  const renderSetup = () => {
    let zone = null;
    const out = h('div', {'aria-live': 'polite'});
    const startBtn = h('button.primary', {type: 'button', disabled: true, dataset: {test: 'start-recognition'},
      onclick: () => start(zone, out)}, 'Start');
    const estop = new EstopCheck(app, () => refresh());
    cleanups.push(() => estop.close());
    const detector = new ZoneDetector(app, {onDetected: () => refresh(), onReset: () => { zone = null; refresh(); },
      onConfirmed: (z) => { zone = z; refresh(); }});
    cleanups.push(() => detector.close());
    const refresh = () => {
      startBtn.disabled = !(zone && estop.clear);
      guide.set(!zone ? (detector.zone ? 1 : 0) : !estop.clear ? 2 : 3);
    };
    fill(work, detector.el, estop.el, h('section.card', {}, startBtn, out));
    refresh();
  };

  const renderRun = () => {
    const run = app.tasks.current;
    const zone = run.start_zone;
    const canvas = h('canvas.map', {'aria-label': `map of ${zone}`});
    const map = new MapView(canvas);
    map.label = zone;
    const info = h('dl.kv');
    const out = h('div', {'aria-live': 'polite'});
    const pad = new ControlPad(app);
    cleanups.push(() => pad.close());
    let recFb = null;
    let finishing = false;
    const subs = [
      app.ros.subscribe('/map', 'nav_msgs/OccupancyGrid', (m) => map.setGrid(m),
        {compression: 'png', throttle_rate: 2000, queue_length: 1}),
      // the pose in the mapping's frame from tf (no amcl runs while gmapping maps), bridged by the server
      app.ros.subscribe('/mission_manager/robot_pose', 'geometry_msgs/PoseStamped', (m) => map.setPose({pose: m}),
        {throttle_rate: 250, queue_length: 1}),
      app.ros.subscribe('/goal_profiler/waypoints', 'nav_msgs/Path', (m) => map.setPath(m),
        {throttle_rate: 1000, queue_length: 1}),
      app.ros.subscribe('/recognition/feedback', 'advanrobot_msgs/RecognitionActionFeedback', (m) => {
        recFb = m.feedback;
        update();
      }, {throttle_rate: 500, queue_length: 1}),
    ];
    cleanups.push(() => subs.forEach((s) => s.unsubscribe()));
    const onResize = () => map.draw();
    window.addEventListener('resize', onResize);
    cleanups.push(() => window.removeEventListener('resize', onResize));

    const nextZone = async () => {
      const zones = (await app.siteZones()).map((z) => z.name);
      const i = zones.indexOf(zone);
      return i >= 0 && i + 1 < zones.length ? zones[i + 1] : null;
    };
    const detectNext = async () => {
      fill(out, notice('info', 'Looking for the next zone\'s QR code…'));
      try {
        const r = await app.ros.callService('/detect_zone', 'advanrobot_msgs/DetectZone', {}, 20000);
        if (r.status === 0 && r.zone.name !== zone) {
          fill(out, notice('ok', `The next zone's code is in view: ${r.zone.name}. The recognition of ${zone} ends ` +
            'by itself in a moment.'));
          guide.set(5, `${r.zone.name}'s code detected.`);
        } else if (r.status === 0) {
          fill(out, notice('warn', `The code in view is ${zone}'s own start: drive on to the next zone's code.`));
        } else {
          fill(out, notice('warn', `${r.message} Drive the robot in front of the next zone's code.`));
        }
      } catch (err) {
        fill(out, notice('error', `Zone detection failed: ${err.message}`));
      }
    };
    const finish = () => {
      try {
        finishing = true;
        app.tasks.cancel();
        fill(out, notice('info', `Finishing: the map and the waypoints of ${zone} are being saved…`));
      } catch (err) {
        fill(out, notice('error', err.message));
      }
    };
    const actions = h('div.row');
    const mapCard = h('section.card', {}, h('h3', {}, `Map of ${zone}`), canvas,
      h('p.muted', {}, 'Red: the robot. Blue: interest points (waypoints) linked in the order recorded.'));
    fill(work, mapCard, pad.el, h('section.card', {}, h('h3', {}, 'Recognition'), info, actions, out));

    const update = () => {
      const r = app.tasks.current;
      if (!r || r.type !== TaskType.RECOGNITION) return;
      fill(info, h('dt', {}, 'Zone'), h('dd', {}, zone),
        h('dt', {}, 'Stage'), h('dd', {dataset: {test: 'recognition-stage'}},
          r.result ? 'ended' : recFb ? STAGE_TEXT[recFb.stage] || recFb.stage : r.status.toLowerCase()),
        h('dt', {}, 'Waypoints'), h('dd', {}, recFb ? String(recFb.waypoints) : '–'),
        h('dt', {}, 'Distance'), h('dd', {}, recFb ? `${recFb.distance.toFixed(1)} m` : '–'),
        h('dt', {}, 'Duration'), h('dd', {}, fmtDuration((Date.now() - r.startedAt) / 1000)));
      if (!r.result) {
        guide.set(recFb && recFb.stage === 'MAPPING' ? (recFb.distance > 1 ? 5 : 4) : 3);
        fill(actions, h('button', {type: 'button', onclick: detectNext}, 'Detect next zone'),
          h('button.primary', {type: 'button', dataset: {test: 'finish-recognition'}, onclick: finish},
            'Finish recognition'));
        return;
      }
      const res = r.result;
      const good = res.outcome === 'SUCCEEDED';
      guide.set(6);
      pad.release();
      fill(out, notice(good ? 'ok' : 'error', `Recognition of ${zone} ${res.outcome.toLowerCase()}: ${res.message}`));
      nextZone().then((next) => {
        fill(actions,
          good && next && !finishing ? h('button.primary', {type: 'button', onclick: () => {
            app.tasks.clear();
            start(next, out);
          }}, `Go on with ${next}`) : null,
          h('button', {type: 'button', onclick: () => { app.tasks.clear(); render(); }}, good ? 'Finish' : 'Back'));
      }).catch((err) => fill(actions, notice('error', err.message)));
    };
    app.tasks.addEventListener('update', update);
    cleanups.push(() => app.tasks.removeEventListener('update', update));
    const tick = setInterval(() => { if (!app.tasks.current?.result) update(); }, 1000);
    cleanups.push(() => clearInterval(tick));
    update();
    map.draw();
  };

  const render = () => {
    flush();
    const run = app.tasks.current;
    if (run && run.type === TaskType.RECOGNITION) renderRun();
    else if (app.tasks.running) fill(work, busyNotice(app));
    else renderSetup();
  };
  render();
  return flush;
}
