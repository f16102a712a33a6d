// The rosbridge link of the page: roslibjs over one websocket, kept alive across Wi-Fi drops.
//
// roslibjs does not reconnect, and a new ROSLIB.Ros forgets every subscription and advertisement. RosLink keeps
// a registry of what the page wants (subscriptions, advertised topics, action clients with their open goals) and
// replays it on every new connection, with exponential backoff between attempts. Handles given to the views
// survive reconnections, so views never need to know the link dropped.

const UNAUTHORIZED_CLOSE = 4401;  // contract: no or expired session

export class Backoff {
  /** Delays in ms: initial, initial*factor, ... capped at maxMs; jitter (0..1) spreads clients apart. */
  constructor({initialMs = 500, maxMs = 8000, factor = 2, jitter = 0.2, random = Math.random} = {}) {
    Object.assign(this, {initialMs, maxMs, factor, jitter, random});
    this.attempt = 0;
  }

  next() {
    const base = Math.min(this.maxMs, this.initialMs * this.factor ** this.attempt);
    this.attempt += 1;
    return Math.round(base * (1 + this.jitter * (2 * this.random() - 1)));
  }

  reset() { this.attempt = 0; }
}

export class RosLink extends EventTarget {
  /**
   * url: ws URL of the rosbridge endpoint, or a function returning it (the token may change between attempts).
   * roslib: the ROSLIB global (injected for tests).
   */
  constructor({url, roslib = window.ROSLIB, backoff = new Backoff()}) {
    super();
    this.url = url;
    this.ROSLIB = roslib;
    this.backoff = backoff;
    this.ros = null;
    this.state = 'idle';         // idle | connecting | connected | reconnecting | unauthorized | stopped
    this.subs = new Set();       // {name, type, opts, callback, topic}
    this.pubs = new Set();       // {name, type, topic}
    this.actions = new Set();    // {serverName, actionName, client, goals: Map}
    this.connections = 0;        // how many times the link came up (1 + reconnections)
    this.timer = null;
  }

  _setState(state, detail = '') {
    this.state = state;
    this.dispatchEvent(new CustomEvent('state', {detail: {state, detail}}));
  }

  start() {
    if (this.state === 'connected' || this.state === 'connecting') return;
    this._open(this.connections ? 'reconnecting' : 'connecting');
  }

  stop() {
    clearTimeout(this.timer);
    this._close();
    this._setState('stopped');
  }

  _close() {
    if (!this.ros) return;
    const ros = this.ros;
    this.ros = null;
    ros.removeAllListeners();
    try { ros.close(); } catch { /* already closed */ }
  }

  _open(state) {
    this._close();
    this._setState(state);
    const url = typeof this.url === 'function' ? this.url() : this.url;
    const ros = new this.ROSLIB.Ros({url});
    this.ros = ros;
    ros.on('connection', () => {
      if (ros !== this.ros) return;
      this.backoff.reset();
      this.connections += 1;
      this._replay(ros);
      this._setState('connected');
    });
    ros.on('close', (event) => {
      if (ros !== this.ros) return;
      this._dropped(event && event.code, event && event.reason);
    });
    ros.on('error', () => { /* a close event follows; handled there */ });
    // rosbridge status ops: errors of our ops, e.g. a refused publish. roslibjs emits them as 'status', or as
    // 'status:<op id>' when the server names the op; both reach the page.
    ros.onAny((event, msg) => {
      if (ros === this.ros && typeof event === 'string' && (event === 'status' || event.startsWith('status:'))) {
        this.dispatchEvent(new CustomEvent('server-status', {detail: msg}));
      }
    });
  }

  _dropped(code, reason) {
    this._close();
    for (const s of this.subs) s.topic = null;
    for (const p of this.pubs) p.topic = null;
    for (const a of this.actions) a.client = null;
    if (code === UNAUTHORIZED_CLOSE) {
      this._setState('unauthorized', reason || 'session expired: log in again');
      return;
    }
    if (this.state === 'stopped') return;
    const delay = this.backoff.next();
    this._setState('reconnecting', `next attempt in ${(delay / 1000).toFixed(1)} s`);
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this._open('reconnecting'), delay);
  }

  /** Re-create every topic, advertisement and action client on a fresh connection. */
  _replay(ros) {
    for (const p of this.pubs) this._advertise(ros, p);
    for (const s of this.subs) this._subscribe(ros, s);
    for (const a of this.actions) this._actionClient(ros, a);
  }

  _subscribe(ros, s) {
    s.topic = new this.ROSLIB.Topic({ros, name: s.name, messageType: s.type, ...s.opts});
    s.topic.subscribe(s.callback);
  }

  _advertise(ros, p) {
    p.topic = new this.ROSLIB.Topic({ros, name: p.name, messageType: p.type, queue_size: 1});
    p.topic.advertise();
  }

  _actionClient(ros, a) {
    a.client = new this.ROSLIB.ActionClient({ros, serverName: a.serverName, actionName: a.actionName,
      timeout: 0});
    for (const goal of a.goals.values()) {  // open goals follow the link: their events come from the new client
      goal.actionClient = a.client;
      a.client.goals[goal.goalID] = goal;
    }
  }

  get connected() { return this.state === 'connected'; }

  /** opts: throttle_rate [ms], queue_length, compression ('none' | 'png'). Returns {unsubscribe()}. */
  subscribe(name, type, callback, opts = {}) {
    const s = {name, type, opts, callback, topic: null};
    this.subs.add(s);
    if (this.connected) this._subscribe(this.ros, s);
    return {
      unsubscribe: () => {
        this.subs.delete(s);
        if (s.topic) s.topic.unsubscribe(s.callback);
        s.topic = null;
      },
    };
  }

  /** Returns {publish(msg) -> bool, unadvertise()}; publish is false (dropped) while disconnected. */
  advertise(name, type) {
    const p = {name, type, topic: null};
    this.pubs.add(p);
    if (this.connected) this._advertise(this.ros, p);
    return {
      publish: (msg) => {
        if (!p.topic || !this.connected) return false;
        p.topic.publish(new this.ROSLIB.Message(msg));
        return true;
      },
      unadvertise: () => {
        this.pubs.delete(p);
        if (p.topic && this.connected) p.topic.unadvertise();
        p.topic = null;
      },
    };
  }

  /** Resolves with the response values; rejects with an Error carrying the server's message. */
  callService(name, type, request = {}, timeoutMs = 15000) {
    return new Promise((resolve, reject) => {
      if (!this.connected) {
        reject(new Error(`not connected to the robot (${this.state}); wait for the link and retry`));
        return;
      }
      const timer = setTimeout(() => reject(new Error(`${name} did not answer within ${timeoutMs / 1000} s`)),
        timeoutMs);
      const service = new this.ROSLIB.Service({ros: this.ros, name, serviceType: type});
      service.callService(new this.ROSLIB.ServiceRequest(request),
        (values) => { clearTimeout(timer); resolve(values); },
        (error) => { clearTimeout(timer); reject(new Error(`${name}: ${error}`)); });
    });
  }

  /** An action client that follows the link; sendGoal(goal, {feedback, status, result}) -> {goalID, cancel()}. */
  actionClient(serverName, actionName) {
    const a = {serverName, actionName, client: null, goals: new Map()};
    this.actions.add(a);
    if (this.connected) this._actionClient(this.ros, a);
    return {
      sendGoal: (goalMessage, handlers = {}) => {
        if (!a.client || !this.connected) {
          throw new Error('not connected to the robot; wait for the link to come back and press Start again');
        }
        const goal = new this.ROSLIB.Goal({actionClient: a.client, goalMessage});
        a.goals.set(goal.goalID, goal);
        if (handlers.feedback) goal.on('feedback', handlers.feedback);
        if (handlers.status) goal.on('status', handlers.status);
        goal.on('result', (result) => {
          a.goals.delete(goal.goalID);
          if (a.client) delete a.client.goals[goal.goalID];
          if (handlers.result) handlers.result(result, goal.status);
        });
        goal.send();
        return {
          goalID: goal.goalID,
          cancel: () => { if (a.client && this.connected) goal.cancel(); else throw new Error('not connected'); },
          forget: () => { a.goals.delete(goal.goalID); if (a.client) delete a.client.goals[goal.goalID]; },
        };
      },
      close: () => { this.actions.delete(a); },
    };
  }
}
