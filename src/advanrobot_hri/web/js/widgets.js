// Pieces shared by the procedures: zone detection with confirmation, the emergency-stop check, the control pad.
import {fill, h, notice} from './dom.js';
import {TaskTypeName, TaskView} from './task.js';
import {plainWords} from './words.js';

const DETECT_STATUS = {0: 'OK', 1: 'NO_CODE', 2: 'UNKNOWN_PAYLOAD', 3: 'OFF_CENTRE', 4: 'NO_IMAGE'};

/** Detect Zone (detect_zone service) and its confirmation (thesis §4.4.1 steps 3-5). */
export class ZoneDetector {
  constructor(app, {label = 'Detect zone', onDetected = () => {}, onConfirmed = () => {}, onReset = () => {}} = {}) {
    this.app = app;
    this.zone = null;
    this.confirmed = false;
    this.callbacks = {onDetected, onConfirmed, onReset};
    this.button = h('button.primary', {type: 'button', dataset: {test: 'detect-zone'}, onclick: () => this.detect()},
      label);
    this.out = h('div.detect-out', {'aria-live': 'polite'});
    this.drive = h('div.drive-out');
    this.pad = null;
    this.el = h('section.card.detector', {}, h('h3', {}, 'Zone'),
      h('p.muted', {}, 'Place the robot in front of the zone\'s QR code, inside the red mark of the camera.'),
      this.button, this.out, this.drive);
  }

  /** Guided "drive to the zone's QR code": an operator left away from a code drives the robot there with the pad
   * (/teleop/cmd_vel, within the access list's limits), step by step, then detects again. */
  offerDrive(status) {
    if (this.pad) return;
    const first = status === 'OFF_CENTRE' ? 'The code is in view but off centre: turn a little towards it.'
      : 'Look around the robot for the zone\'s QR code (a square code on a sign at the start of the zone).';
    const open = h('button.primary', {type: 'button', dataset: {test: 'drive-to-code'}, onclick: () => {
      this.pad = new ControlPad(this.app);
      fill(this.drive, h('section.guided-drive', {dataset: {test: 'guided-drive'}},
        h('h4', {}, 'Drive to the zone\'s QR code'),
        h('ol', {}, h('li', {}, first),
          h('li', {}, 'Hold ◀ or ▶ to turn the robot until its front faces the code.'),
          h('li', {}, 'Hold ▲ to drive slowly towards it; stop about one metre in front of it.'),
          h('li', {}, 'Press Detect zone again. If the code is off centre, turn a little and detect again.')),
        h('p.muted', {}, 'Keep people and carts out of the way; release the button to stop at once. The emergency ' +
          'stop on the robot always works.'), this.pad.el,
        h('button', {type: 'button', onclick: () => this.closeDrive()}, 'Close the pad')));
    }}, 'Drive the robot to the QR code');
    fill(this.drive, h('div.row', {}, open));
  }

  closeDrive() {
    if (this.pad) this.pad.close();
    this.pad = null;
    fill(this.drive);
  }

  close() { this.closeDrive(); }

  async detect() {
    this.button.disabled = true;
    this.zone = null;
    this.confirmed = false;
    this.callbacks.onReset();
    fill(this.out, notice('info', 'Looking for the QR code…'));
    try {
      const r = await this.app.ros.callService('/detect_zone', 'advanrobot_msgs/DetectZone', {}, 20000);
      const status = DETECT_STATUS[r.status] || String(r.status);
      if (status === 'OK') {
        this.closeDrive();
        this.zone = r.zone.name;
        this.callbacks.onDetected(this.zone);
        fill(this.out, notice('ok', `Detected zone ${r.zone.name}. ${r.message || ''}`),
          h('p', {}, `Is the robot at the start of ${r.zone.name}?`),
          h('div.row', {},
            h('button.primary', {type: 'button', dataset: {test: 'confirm-zone'}, onclick: () => this.confirm()},
              `Yes, ${r.zone.name}`),
            h('button', {type: 'button', onclick: () => this.detect()}, 'No, detect again')));
      } else {
        const hint = {NO_CODE: 'No QR code in view: turn the robot towards the zone\'s code and detect again.',
          OFF_CENTRE: 'The code is off centre: move the robot until the code is inside the red mark, then detect again.',
          UNKNOWN_PAYLOAD: 'This code names no zone of the site: check you are at one of this site\'s codes.',
          NO_IMAGE: 'No camera image: check the camera (Administration → Diagnostics).'}[status] || '';
        fill(this.out, notice('warn', `${r.message || status}`), hint ? h('p.muted', {}, hint) : null);
        if (status === 'NO_CODE' || status === 'OFF_CENTRE') this.offerDrive(status);
      }
    } catch (err) {
      fill(this.out, notice('error', `Zone detection failed: ${err.message}`));
    } finally {
      this.button.disabled = false;
    }
  }

  confirm() {
    this.confirmed = true;
    fill(this.out, notice('ok', `Zone ${this.zone} confirmed.`));
    this.callbacks.onConfirmed(this.zone);
  }
}

/** The emergency stop as the robot reports it (/emergency_stop), with the instruction to release it. */
export class EstopCheck {
  constructor(app, onChange = () => {}) {
    this.app = app;
    this.el = h('section.card.estop-check', {}, h('h3', {}, 'Emergency stop'), h('div'));
    this.onChange = onChange;
    this.update = () => { this.render(); this.onChange(this.clear); };
    app.status.addEventListener('change', this.update);
    this.render();
  }

  get clear() { return this.app.status.estop === false; }

  render() {
    const estop = this.app.status.estop;
    fill(this.el.lastChild, estop === true
      ? notice('error', 'The emergency stop is PRESSED. Release it (turn the red button) before starting.')
      : estop === false ? notice('ok', 'The emergency stop is released.')
        : notice('warn', 'The emergency stop state is not known yet (no message from the robot).'));
  }

  close() { this.app.status.removeEventListener('change', this.update); }
}

/**
 * A control pad publishing geometry_msgs/Twist on /teleop/cmd_vel (the twist_mux's teleop input, above the RFID
 * twist and navigation) while a direction is held (pointer or arrow keys),
 * at 5 Hz; releasing sends a zero twist. Speeds in m/s and rad/s (REP 103).
 */
export class ControlPad {
  constructor(app, {maxLinearMps = 0.3, maxAngularRps = 0.8} = {}) {
    this.app = app;
    this.pub = app.ros.advertise('/teleop/cmd_vel', 'geometry_msgs/Twist');
    this.max = {linear: maxLinearMps, angular: maxAngularRps};
    this.command = null;
    this.timer = null;
    this.scale = h('input', {type: 'range', min: '0.2', max: '1', step: '0.1', value: '0.6',
      'aria-label': 'speed'});
    const btn = (label, dir, aria) => h('button.pad-btn', {type: 'button', 'aria-label': aria, dataset: {dir},
      onpointerdown: (e) => { e.preventDefault(); this.hold(dir); },
      onpointerup: () => this.release(), onpointerleave: () => this.release(), onpointercancel: () => this.release(),
      oncontextmenu: (e) => e.preventDefault()}, label);
    this.el = h('section.card.pad', {}, h('h3', {}, 'Control pad'),
      h('div.pad-grid', {},
        h('span'), btn('▲', 'forward', 'forward'), h('span'),
        btn('◀', 'left', 'turn left'), h('button.pad-btn.stop', {type: 'button', onclick: () => this.release()}, '■'),
        btn('▶', 'right', 'turn right'),
        h('span'), btn('▼', 'back', 'backward'), h('span')),
      h('label.speed', {}, 'Speed ', this.scale),
      h('p.muted', {}, 'Hold a direction to move; release to stop. Arrow keys work on a keyboard.'));
    this.keys = {ArrowUp: 'forward', ArrowDown: 'back', ArrowLeft: 'left', ArrowRight: 'right'};
    this.onKeyDown = (e) => { if (this.keys[e.key] && !e.repeat) { e.preventDefault(); this.hold(this.keys[e.key]); } };
    this.onKeyUp = (e) => { if (this.keys[e.key]) this.release(); };
    this.onHide = () => this.release();
    window.addEventListener('keydown', this.onKeyDown);
    window.addEventListener('keyup', this.onKeyUp);
    window.addEventListener('blur', this.onHide);
    document.addEventListener('visibilitychange', this.onHide);
  }

  twist(dir) {
    const k = Number(this.scale.value);
    const lin = {forward: 1, back: -1}[dir] || 0;
    const ang = {left: 1, right: -1}[dir] || 0;
    return {linear: {x: lin * k * this.max.linear, y: 0, z: 0}, angular: {x: 0, y: 0, z: ang * k * this.max.angular}};
  }

  hold(dir) {
    this.command = this.twist(dir);
    this.publish();
    clearInterval(this.timer);
    this.timer = setInterval(() => this.publish(), 200);
  }

  publish() {
    if (this.command && !this.pub.publish(this.command)) this.app.toast('warn', 'Not connected: the robot did not get the command.');
  }

  release() {
    clearInterval(this.timer);
    this.timer = null;
    if (this.command) this.pub.publish({linear: {x: 0, y: 0, z: 0}, angular: {x: 0, y: 0, z: 0}});
    this.command = null;
  }

  close() {
    this.release();
    window.removeEventListener('keydown', this.onKeyDown);
    window.removeEventListener('keyup', this.onKeyUp);
    window.removeEventListener('blur', this.onHide);
    document.removeEventListener('visibilitychange', this.onHide);
    this.pub.unadvertise();
  }
}

/** The notice shown instead of a procedure while another task of this page runs, with a link to its view. */
export function busyNotice(app) {
  const run = app.tasks.current;
  const type = run ? run.type : null;
  return h('div', {}, notice('warn', `A ${plainWords(TaskTypeName[type]) || ''} task is running; wait until it ends, or stop it ` +
    'from its view.'), TaskView[type] ? h('a', {href: TaskView[type]}, 'Open the running task') : null);
}
