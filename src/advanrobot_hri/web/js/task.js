// Tasks of the task manager (advanrobot_msgs/TaskAction on `task_manager`), the one entry point for user tasks.
// The tracker lives as long as the page, so a task's progress survives moving between views and reconnections.

import {plainWords} from './words.js';

export const TaskType = {RECOGNITION: 0, INVENTORY: 1, MANUAL_INVENTORY: 2, TELEOP: 3, HALT: 4, REBOOT: 5, DIAGNOSE: 6};
export const TaskTypeName = Object.fromEntries(Object.entries(TaskType).map(([k, v]) => [v, k]));
/** Where the page shows a running task of each type. */
export const TaskView = {0: '#/recognition', 1: '#/inventory', 2: '#/admin/manual', 3: '#/admin/teleop'};
export const GOAL_STATUS = ['PENDING', 'ACTIVE', 'PREEMPTED', 'SUCCEEDED', 'ABORTED', 'REJECTED', 'PREEMPTING',
  'RECALLING', 'RECALLED', 'LOST'];

export class TaskTracker extends EventTarget {
  /**
   * client: a RosLink action client on `task_manager`; cancelAll(): cancels any goal of the task manager;
   * fetchTask(id): the task's row from the history (GET /api/tasks/{id}), for results the link missed.
   */
  constructor(client, cancelAll, fetchTask = null, {resultGraceMs = 3000} = {}) {
    super();
    this.client = client;
    this.cancelAll = cancelAll;
    this.fetchTask = fetchTask;
    this.resultGraceMs = resultGraceMs;
    this.current = null;   // {type, start_zone, zones, goal, status, feedback, result, curve, t0, startedAt, taskId}
    this.pendingCheck = null;
    this.finished = new Set();   // task ids whose result the page has: a late summary must not adopt them again
  }

  _newRun(type, start_zone, zones) {
    return {type, start_zone, zones: [...zones], goal: null, status: 'PENDING', statusText: '', feedback: null,
      result: null, resultStatus: '', curve: [], t0: null, startedAt: Date.now(), mission: null, taskId: null,
      seenRunning: false, adopted: false};
  }

  _emit() { this.dispatchEvent(new CustomEvent('update', {detail: this.current})); }

  /** Send a goal; throws (with a message for the user) when not connected or a task of ours still runs. */
  start(type, {start_zone = '', zones = []} = {}, requestedBy = '') {
    if (this.current && !this.current.result) {
      throw new Error(`a ${plainWords(TaskTypeName[this.current.type])} task is still running; finish or cancel it first`);
    }
    const run = this._newRun(type, start_zone, zones);
    run.goal = this.client.sendGoal({type, start_zone, zones: [...zones], requested_by: requestedBy}, {
      feedback: (fb) => { run.feedback = fb; this._emit(); },
      status: (s) => { run.status = GOAL_STATUS[s.status] || String(s.status); run.statusText = s.text || ''; this._emit(); },
      result: (result, status) => {
        run.result = result;
        run.resultStatus = status ? GOAL_STATUS[status.status] : '';
        this._emit();
      },
    });
    this.current = run;
    this._emit();
    return run;
  }

  get running() { return Boolean(this.current && !this.current.result); }

  cancel() {
    if (this.current && !this.current.result && this.current.goal) this.current.goal.cancel();
    else this.cancelAll();
  }

  /**
   * A /task_manager/summary update. It draws the items-over-time curve (stamps in the task manager's clock),
   * adopts a task this page did not start (another phone, the scheduler, a reloaded page) so its progress shows,
   * and ends a run whose result the page missed (the link was down when it came) from the history.
   */
  onSummary(summary) {
    if (!summary || !summary.task) return;
    const task = summary.task;
    let run = this.current;
    if (task.state === 'IDLE') {
      if (run && !run.result && run.seenRunning) this._checkMissedResult(run);
      return;
    }
    if (run && run.result && run.result.task_id) this.finished.add(run.result.task_id);
    if (!run || run.result) {
      const type = TaskType[task.task_type];
      if (type === undefined || this.finished.has(task.task_id)) return;
      run = this._newRun(type, '', []);
      run.adopted = true;
      run.status = 'ACTIVE';
      this.current = run;
      this._fillFromHistory(run, task.task_id);
    }
    run.seenRunning = true;
    if (task.task_id !== null && task.task_id !== undefined) run.taskId = task.task_id;
    if (run.adopted) run.feedback = {state: task.state, progress: task.progress, items: task.items, message: task.message};
    if (run.t0 === null) run.t0 = summary.stamp;
    const t = summary.stamp - run.t0;
    run.elapsed = t;   // [s] in the task manager's clock (sim time in the simulator)
    const last = run.curve[run.curve.length - 1];
    if (!last || last[1] !== summary.task.items || t - last[0] > 5) run.curve.push([t, summary.task.items]);
    this._emit();
  }

  async _fillFromHistory(run, taskId) {
    if (!this.fetchTask || taskId === null || taskId === undefined) return;
    try {
      const row = await this.fetchTask(taskId);
      run.start_zone = row.start_zone || '';
      run.zones = Array.isArray(row.zones) ? row.zones : [];
      this._emit();
    } catch { /* the progress shows without the zones */ }
  }

  _checkMissedResult(run) {
    if (this.pendingCheck || !this.fetchTask || run.taskId === null) return;
    this.pendingCheck = setTimeout(async () => {
      this.pendingCheck = null;
      if (run.result || this.current !== run) return;
      try {
        const row = await this.fetchTask(run.taskId);
        if (run.result || !row.end) return;
        run.goal && run.goal.forget();
        run.result = {task_id: row.id, outcome: row.status, message: row.result || '', items: row.items || 0,
          duration: row.duration || 0, distance: row.distance || 0};
        run.resultStatus = row.status;
        this._emit();
      } catch { /* tried again at the next summary */ }
    }, this.resultGraceMs);
  }

  /** A mission_manager `mission` feedback (current zone block of the inventory progress). */
  onMissionFeedback(fb) {
    if (!this.current || this.current.result) return;
    this.current.mission = fb;
    this._emit();
  }

  /** The server refused our goal (e.g. an admin-only task asked by an operator): the run ends REFUSED. */
  refused(reason) {
    const run = this.current;
    if (!run || run.result) return;
    run.goal.forget();
    run.result = {task_id: 0, outcome: 'REFUSED', message: reason, items: 0, duration: 0, distance: 0};
    run.resultStatus = 'REJECTED';
    this._emit();
  }

  /** Forget a finished task (the view goes back to its first step). */
  clear() {
    if (this.current && this.current.result) { this.current = null; this._emit(); }
  }
}
