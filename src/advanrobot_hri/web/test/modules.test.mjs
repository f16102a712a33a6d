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
