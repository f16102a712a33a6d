// Entry point of the page: session, the rosbridge link, the robot status shared by all views, and the router.
import {Api} from './api.js';
import {fill, h, notice} from './dom.js';
import {icon} from './icons.js';
import {RosLink} from './ros.js';
import {TaskTracker, TaskTypeName} from './task.js';
import {latencyClass, latencyText, plainWords} from './words.js';
import * as validate from './validate.js';
import * as admin from './views/admin.js';
import * as guidelines from './views/guidelines.js';
import * as home from './views/home.js';
import * as inventory from './views/inventory.js';
import * as recognition from './views/recognition.js';
import * as reports from './views/reports.js';

const VIEWS = {home, inventory, recognition, reports, guidelines, admin, administration: admin};
const LATENCY_PERIOD_MS = 5000;

/** The robot's state as the page last heard it; 'change' fires on every update. */
class RobotStatus extends EventTarget {
  constructor() {
    super();
    this.battery = null;     // {fraction 0..1, charging}
    this.estop = null;       // true pressed, false released, null unknown
    this.summary = null;     // /task_manager/summary JSON
    this.site = null;        // GET /api/site (mission_manager/site JSON)
    this.link = 'idle';      // RosLink state
    this.linkDetail = '';
    this.latencyMs = null;   // HTTP round trip to the robot [ms]
  }

  set(fields) {
    Object.assign(this, fields);
    this.dispatchEvent(new CustomEvent('change', {detail: fields}));
  }
}

class App {
  constructor() {
    this.api = new Api();
    this.status = new RobotStatus();
    this.session = null;
    this.ros = null;
    this.view = null;
    this.main = document.getElementById('main');
    this._guidelines = null;
    this.api.onUnauthorized = (detail) => this.loggedOut(`Your session ended (${detail}). Log in again.`);
    window.addEventListener('hashchange', () => this.route());
    document.getElementById('logout').addEventListener('click', () => this.logout());
    this.status.addEventListener('change', () => this.renderStatusBar());
  }

  async boot() {
    try {
      this.session = await this.api.get('/api/session', {quiet401: true});
      this.loggedIn();
    } catch (err) {
      this.showLogin(err.status === 401 ? '' : err.message);
    }
  }

  // ----------------------------------------------------------------------------------------- session
  showLogin(message = '') {
    document.body.classList.add('logged-out');
    this.teardownView();
    const user = h('input', {id: 'login-user', name: 'username', autocomplete: 'username', required: true});
    const pass = h('input', {id: 'login-pass', name: 'password', type: 'password', autocomplete: 'current-password',
      required: true});
    const out = h('div', {'aria-live': 'polite'}, message ? notice('warn', message) : null);
    const button = h('button.primary', {type: 'submit'}, 'Log in');
    const form = h('form.card.login', {novalidate: true, onsubmit: async (e) => {
      e.preventDefault();
      const u = validate.username(user.value);
      const p = validate.password(pass.value);
      if (!u.ok || !p.ok) { fill(out, notice('error', (u.ok ? p : u).error)); return; }
      button.disabled = true;
      fill(out, notice('info', 'Logging in…'));
      try {
        const r = await this.api.post('/api/login', {username: u.value, password: p.value}, {quiet401: true});
        this.api.setToken(r.token);
        this.session = {username: r.username, role: r.role, expires_at: r.expires_at};
        this.loggedIn();
      } catch (err) {
        fill(out, notice('error', err.status === 401 ? `Login refused: ${err.message}` : err.message));
        pass.value = '';
      } finally {
        button.disabled = false;
      }
    }},
    h('h2', {}, 'Log in to the robot'),
    h('label', {for: 'login-user'}, 'User name'), user,
    h('label', {for: 'login-pass'}, 'Password'), pass, button, out,
    h('p.muted', {}, 'Ask the store manager for an account. Administration needs an administrator account.'));
    fill(this.main, form);
    user.focus();
  }

  loggedIn() {
    document.body.classList.remove('logged-out');
    document.body.classList.toggle('is-admin', this.session.role === 'admin');
    fill(document.getElementById('who'), `${this.session.username} (${this.session.role})`);
    this.connect();
    clearInterval(this.pingTimer);
    this.pingTimer = setInterval(() => this.ping(), LATENCY_PERIOD_MS);
    this.ping();
    this.route();
  }

  loggedOut(message) {
    clearInterval(this.pingTimer);
    if (this.ros) this.ros.stop();
    this.ros = null;
    this.session = null;
    this.api.setToken('');
    this.showLogin(message);
  }

  async logout() {
    try { await this.api.post('/api/logout', {}, {quiet401: true}); } catch { /* the session is dropped anyway */ }
    this.loggedOut('You are logged out.');
  }

  /** Network icon: HTTP round trip to the robot (the websocket has no ping op in rosbridge v2). */
  async ping() {
    const t0 = performance.now();
    try {
      const s = await this.api.get('/api/session', {timeoutMs: 4000});
      this.status.set({latencyMs: Math.round(performance.now() - t0)});
      if (this.session) this.session.expires_at = s.expires_at;
    } catch (err) {
      if (err.status !== 401) this.status.set({latencyMs: null});
    }
  }

  // -------------------------------------------------------------------------------------------- ROS
  wsUrl() {
    // no token in the URL (it would reach logs and history): the handshake carries the HttpOnly session cookie
    const scheme = location.protocol === 'https:' ? 'wss' : 'ws';
    return `${scheme}://${location.host}/rosbridge`;
  }

  connect() {
    if (this.ros) this.ros.stop();
    const ros = new RosLink({url: () => this.wsUrl()});
    this.ros = ros;
    ros.addEventListener('state', (e) => {
      this.status.set({link: e.detail.state, linkDetail: e.detail.detail});
      if (e.detail.state === 'unauthorized') {
        this.loggedOut(`The robot ended your session (it may have restarted): log in again. (${e.detail.detail})`);
      }
    });
    ros.addEventListener('server-status', (e) => {
      const m = e.detail;
      if (m.level === 'error' || m.level === 'warning') this.toast(m.level === 'error' ? 'error' : 'warn', m.msg);
      if (m.level === 'error' && String(m.id || '').includes('task_manager/goal')) this.tasks.refused(m.msg);
    });
    // the status every view shows (header icons); kept for the whole session, replayed on reconnection
    ros.subscribe('/battery_state', 'sensor_msgs/BatteryState', (m) => this.status.set({
      battery: {fraction: m.percentage, charging: m.power_supply_status === 1}}), {throttle_rate: 2000, queue_length: 1});
    ros.subscribe('/emergency_stop', 'std_msgs/Bool', (m) => this.status.set({estop: Boolean(m.data)}),
      {queue_length: 1});
    ros.subscribe('/task_manager/summary', 'std_msgs/String', (m) => {
      const summary = parseJson(m.data);
      if (!summary) return;
      this.status.set({summary});
      this.tasks.onSummary(summary);
      if (summary.task && typeof summary.task.emergency_stop === 'boolean' && this.status.estop === null) {
        this.status.set({estop: summary.task.emergency_stop});
      }
    }, {throttle_rate: 500, queue_length: 1});
    ros.subscribe('/mission/feedback', 'advanrobot_msgs/MissionActionFeedback', (m) => this.tasks.onMissionFeedback(
      m.feedback), {throttle_rate: 500, queue_length: 1});
    this.cancelPub = ros.advertise('/task_manager/cancel', 'actionlib_msgs/GoalID');
    this.taskClient = ros.actionClient('/task_manager', 'advanrobot_msgs/TaskAction');
    this.tasks = new TaskTracker(this.taskClient, () => this.cancelAllTasks(), (id) => this.api.get(`/api/tasks/${id}`));
    ros.start();
  }

  /** Cancel every goal of the task manager (an empty goal id cancels all, actionlib's convention). */
  cancelAllTasks() {
    if (!this.cancelPub.publish({stamp: {secs: 0, nsecs: 0}, id: ''})) {
      throw new Error('not connected to the robot: the task was not cancelled');
    }
  }

  startTask(type, fields) {
    return this.tasks.start(type, fields, this.session.username);
  }

  /** The guidelines of /api/guidelines, fetched once per session. */
  guidelines() {
    if (!this._guidelines) {
      this._guidelines = this.api.get('/api/guidelines').catch((err) => { this._guidelines = null; throw err; });
    }
    return this._guidelines;
  }

  /**
   * The site's zones, fresh from GET /api/site (the server's copy of the latched `mission_manager/site`): asked
   * when a procedure needs them, so a zone mapped a minute ago by a recognition is offered at once.
   */
  async siteZones() {
    const site = await this.api.get('/api/site');
    this.status.set({site});
    return site.zones || [];
  }

  // ------------------------------------------------------------------------------------------ views
  teardownView() {
    if (this.view && this.view.cleanup) {
      try { this.view.cleanup(); } catch (err) { console.error(err); }
    }
    this.view = null;
  }

  route() {
    if (!this.session) return;
    const [name, ...args] = (location.hash.replace(/^#\/?/, '') || 'home').split('/');
    const module = VIEWS[name] || home;
    this.teardownView();
    for (const a of document.querySelectorAll('nav.menu a')) {
      a.classList.toggle('active', a.getAttribute('href') === `#/${name}`);
    }
    const root = h('div.view', {id: `view-${name}`});
    fill(this.main, root);
    this.view = {cleanup: module.mount(this, root, args.map(decodeURIComponent)) || null};
  }

  // ------------------------------------------------------------------------------------- status bar
  renderStatusBar() {
    const s = this.status;
    const bar = document.getElementById('statusbar');
    const pct = s.battery && Number.isFinite(s.battery.fraction) ? Math.round(100 * s.battery.fraction) : null;
    const low = s.summary && s.summary.task && s.summary.task.battery_low;
    const net = {connected: latencyText(s.latencyMs), connecting: 'connecting…',
      reconnecting: 'reconnecting…', unauthorized: 'logged out', stopped: 'offline', idle: 'offline'}[s.link];
    const task = s.summary && s.summary.task;
    const taskText = task && task.state !== 'IDLE' ? `${plainWords(task.task_type)} ${plainWords(task.state)}`.trim()
      : task ? 'free' : '–';
    fill(bar,
      h(`span.icon.battery.${pct === null ? 'unknown' : low || pct < 20 ? 'bad' : pct < 40 ? 'warn' : 'good'}`,
        {title: 'Battery', dataset: {test: 'battery'}}, icon('battery'), pct === null ? '–' : `${pct} %`,
        s.battery && s.battery.charging ? ' ⚡' : ''),
      h(`span.icon.network.${s.link === 'connected' ? latencyClass(s.latencyMs) : 'bad'}`,
        {title: 'Network: round trip to the robot (green < 0.5 s, amber < 2 s, red above)', dataset: {test: 'network'}},
        icon('network'), net),
      h(`span.icon.estop.${s.estop === true ? 'bad' : s.estop === false ? 'good' : 'unknown'}`,
        {title: 'Emergency stop', dataset: {test: 'estop'}}, icon('estop'),
        s.estop === true ? 'E-STOP PRESSED' : s.estop === false ? 'e-stop released' : 'e-stop ?'),
      h('span.icon.task', {title: 'Current task', dataset: {test: 'task'}}, icon('task'), taskText));
    const banner = document.getElementById('banner');
    if (s.link === 'reconnecting' || s.link === 'connecting') {
      fill(banner, notice('warn', s.link === 'connecting' ? 'Connecting to the robot…'
        : `Connection to the robot lost: reconnecting… ${s.linkDetail}`));
      banner.hidden = false;
    } else {
      banner.hidden = true;
    }
  }

  toast(kind, text) {
    const box = document.getElementById('toasts');
    const el = h(`div.toast.${kind}`, {role: kind === 'error' ? 'alert' : 'status'}, text,
      h('button.close', {type: 'button', 'aria-label': 'close', onclick: () => el.remove()}, '×'));
    box.append(el);
    setTimeout(() => el.remove(), kind === 'error' ? 12000 : 6000);
  }
}

function parseJson(text) {
  try { return JSON.parse(text); } catch { return null; }
}

export {TaskTypeName};
const app = new App();
window.advanrobotApp = app;   // for the end-to-end tests and debugging from the console
app.renderStatusBar();
app.boot();
