// Plain words for a shop employee instead of the robot's internal codes (issue 17, item 7), and the network
// pill's latency classes. No DOM: unit-tested with node (test/modules.test.mjs).

// the mission manager's feedback stages (mission_manager/mission.py)
const STAGES = {
  LOCALISE: 'finding where it is',
  SWITCH_MAP: 'loading the map of the next zone',
  CROSS: 'passing through (zone not counted)',
  DISPATCH: 'reading the shelves',
};

// task and goal states (task_manager's machine and database, actionlib's goal status)
const STATES = {
  IDLE: 'free', RUNNING: 'working', ACTIVE: 'working', PENDING: 'starting', PREEMPTING: 'stopping',
  SUCCEEDED: 'done', FAILED: 'failed', ABORTED: 'failed', CANCELLED: 'stopped', PREEMPTED: 'stopped',
  RECALLED: 'stopped', REFUSED: 'refused', REJECTED: 'refused', INTERRUPTED: 'interrupted', LOST: 'connection lost',
};

const TASK_TYPES = {
  RECOGNITION: 'recognition', INVENTORY: 'inventory', MANUAL_INVENTORY: 'manual inventory',
  TELEOP: 'remote driving', HALT: 'shutdown', REBOOT: 'restart', DIAGNOSE: 'check-up',
};

/** An internal code (a stage, state or task type, any case) as plain words; in other text (the task manager's
 * "DISPATCH zone_1 (1/3)"), each stage code is replaced by its words and the rest kept. */
export function plainWords(code) {
  if (code === null || code === undefined || code === '') return '';
  const key = String(code).trim().toUpperCase();
  return STAGES[key] || STATES[key] || TASK_TYPES[key]
    || String(code).replace(/\b(LOCALISE|SWITCH_MAP|CROSS|DISPATCH)\b/g, (m) => STAGES[m]);
}

/** True for the states a task ends in without doing its work: the report then says why, not what it read. */
export function isFailure(status) {
  return ['FAILED', 'ABORTED', 'REFUSED', 'REJECTED', 'INTERRUPTED', 'LOST'].includes(String(status || '').toUpperCase());
}

// latency of the HTTP round trip to the robot [ms]: green below LATENCY_GOOD_MS, amber below LATENCY_SLOW_MS,
// red above (a pad command held for 2 s is a robot out of the operator's control)
export const LATENCY_GOOD_MS = 500;
export const LATENCY_SLOW_MS = 2000;

/** 'good' | 'warn' | 'bad' of a round-trip time [ms]; null (not measured yet) is 'good' while connected. */
export function latencyClass(ms) {
  if (ms === null || ms === undefined) return 'good';
  if (!Number.isFinite(ms) || ms >= LATENCY_SLOW_MS) return 'bad';
  return ms >= LATENCY_GOOD_MS ? 'warn' : 'good';
}

/** The latency as shown: ms below a second, else seconds with one decimal. */
export function latencyText(ms) {
  if (ms === null || ms === undefined) return 'connected';
  return ms < 1000 ? `${Math.round(ms)} ms` : `${(ms / 1000).toFixed(1)} s`;
}
