// Unit tests of the page's geometry and REST error text: node --test src/advanrobot_hri/web/test/
import assert from 'node:assert/strict';
import {test} from 'node:test';

import {detailText} from '../js/api.js';
import {worldToCell, yawOf} from '../js/canvas.js';
import {TaskTracker} from '../js/task.js';

test('yaw of a quaternion (REP 103: radians, counter-clockwise)', () => {
  assert.equal(yawOf({x: 0, y: 0, z: 0, w: 1}), 0);
  assert.ok(Math.abs(yawOf({x: 0, y: 0, z: Math.SQRT1_2, w: Math.SQRT1_2}) - Math.PI / 2) < 1e-12);
});

test('map frame to grid cells: origin offset and resolution', () => {
  const info = {resolution: 0.05, origin: {position: {x: -0.5, y: -1.0}, orientation: {x: 0, y: 0, z: 0, w: 1}}};
  const [col, row] = worldToCell(info, 0.5, 0.0);
  assert.ok(Math.abs(col - 20) < 1e-9 && Math.abs(row - 20) < 1e-9);
});

test('server errors become one readable sentence', () => {
  assert.equal(detailText('this needs the admin role', 403), 'this needs the admin role');
  assert.equal(detailText([{loc: ['body', 'th_twist'], msg: 'Input should be a valid number'}], 422),
    'th_twist: Input should be a valid number');
  assert.equal(detailText(undefined, 502), 'the server answered 502');
});

/** A fake action client: records goals, lets the test deliver the result. */
function fakeClient() {
  const goals = [];
  return {goals, sendGoal: (msg, handlers) => {
    const g = {msg, handlers, cancelled: false, forgotten: false};
    goals.push(g);
    return {goalID: `g${goals.length}`, cancel: () => { g.cancelled = true; }, forget: () => { g.forgotten = true; }};
  }};
}

test('one task at a time; the items curve follows the summary; a refused goal ends REFUSED', () => {
  const client = fakeClient();
  const tracker = new TaskTracker(client, () => {});
  tracker.start(1, {start_zone: 'zone_1', zones: ['zone_1']}, 'operator');
  assert.deepEqual(client.goals[0].msg, {type: 1, start_zone: 'zone_1', zones: ['zone_1'], requested_by: 'operator'});
  assert.throws(() => tracker.start(0, {}), /still running/);
  tracker.onSummary({stamp: 100, task: {state: 'RUNNING', items: 0}});
  tracker.onSummary({stamp: 101.5, task: {state: 'RUNNING', items: 12}});
  tracker.onSummary({stamp: 102, task: {state: 'RUNNING', items: 12}});
  assert.deepEqual(tracker.current.curve, [[0, 0], [1.5, 12]]);
  client.goals[0].handlers.result({outcome: 'SUCCEEDED', items: 12}, {status: 3});
  assert.equal(tracker.running, false);
  assert.equal(tracker.current.resultStatus, 'SUCCEEDED');
  tracker.clear();
  tracker.start(4, {}, 'operator');
  tracker.refused('task HALT needs the admin role');
  assert.equal(tracker.current.result.outcome, 'REFUSED');
  assert.ok(client.goals[1].forgotten);
});

test('a task started elsewhere is adopted from the summary; a missed result is read from the history', async () => {
  const rows = {7: {id: 7, start_zone: 'zone_1', zones: ['zone_1'], status: 'SUCCEEDED', result: '1 zones', items: 5,
    duration: 9, distance: 3, end: 1000}};
  const tracker = new TaskTracker(fakeClient(), () => {}, async (id) => rows[id], {resultGraceMs: 1});
  tracker.onSummary({stamp: 10, task: {state: 'RUNNING', task_type: 'INVENTORY', task_id: 7, items: 3, progress: 0.5,
    message: 'DISPATCH'}});
  assert.equal(tracker.current.type, 1);
  assert.equal(tracker.current.adopted, true);
  assert.equal(tracker.current.feedback.items, 3);
  await new Promise((r) => setTimeout(r, 5));
  assert.deepEqual(tracker.current.zones, ['zone_1']);
  tracker.onSummary({stamp: 12, task: {state: 'IDLE', task_type: null, task_id: null, items: 5}});
  await new Promise((r) => setTimeout(r, 20));
  assert.equal(tracker.current.result.outcome, 'SUCCEEDED');
  assert.equal(tracker.current.result.items, 5);
});

test('internal codes become plain words; other text is kept', async () => {
  const {plainWords, isFailure} = await import('../js/words.js');
  for (const code of ['DISPATCH', 'CROSS', 'SWITCH_MAP', 'LOCALISE', 'SUCCEEDED', 'ABORTED', 'IDLE', 'TELEOP']) {
    const words = plainWords(code);
    assert.ok(words && !/[A-Z_]{4,}/.test(words), `${code} -> ${words}`);
  }
  assert.equal(plainWords('CROSS'), 'passing through (zone not counted)');
  assert.equal(plainWords('Mission running'), 'Mission running');
  assert.equal(plainWords('DISPATCH zone_1 (1/3)'), 'reading the shelves zone_1 (1/3)');
  assert.equal(plainWords('SWITCH_MAP zone_2 (2/3)'), 'loading the map of the next zone zone_2 (2/3)');
  assert.equal(plainWords(null), '');
  assert.ok(isFailure('FAILED') && isFailure('aborted') && !isFailure('SUCCEEDED') && !isFailure('CANCELLED'));
});

test('latency colours: green below 0.5 s, amber below 2 s, red above', async () => {
  const {latencyClass, latencyText} = await import('../js/words.js');
  assert.equal(latencyClass(null), 'good');
  assert.equal(latencyClass(120), 'good');
  assert.equal(latencyClass(499), 'good');
  assert.equal(latencyClass(500), 'warn');
  assert.equal(latencyClass(1999), 'warn');
  assert.equal(latencyClass(2000), 'bad');
  assert.equal(latencyClass(2900), 'bad');
  assert.equal(latencyClass(Number.NaN), 'bad');
  assert.equal(latencyText(2900), '2.9 s');
  assert.equal(latencyText(87), '87 ms');
});

test('a simulated clock\'s seconds are no date (never 1970); a wall-clock date is shown', async () => {
  const {fmtDate} = await import('../js/dom.js');
  assert.equal(fmtDate(722.5), 'date unknown');
  assert.equal(fmtDate('1970-01-01T00:12:02+00:00'), 'date unknown');
  assert.notEqual(fmtDate('2026-12-19T10:00:00+00:00'), 'date unknown');
  assert.match(fmtDate(1766138400), /2025/);
  assert.equal(fmtDate(null), '–');
});
