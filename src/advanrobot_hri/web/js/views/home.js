// Home (thesis Fig. 4.11): status icons explained, and the main menu.
import {fill, fmtDate, h} from '../dom.js';
import {latencyClass, latencyText, plainWords} from '../words.js';

export function mount(app, root) {
  const grid = h('div.status-grid');
  const next = h('p.muted');
  const help = h('div', {'aria-live': 'polite'});
  let guidelines = [];
  app.guidelines().then((all) => { guidelines = all; render(); }).catch(() => { /* the Guidelines view says why */ });
  const render = () => {
    const s = app.status;
    // a problem on the robot brings its procedure to the home page (the Guidelines "what to do when")
    const problems = [];
    if (s.estop === true) problems.push('emergency_stop');
    if (s.summary && s.summary.task && s.summary.task.battery_low) problems.push('low_battery');
    fill(help, guidelines.filter((g) => problems.includes(g.id)).map((g) => h('section.card.notice.warn',
      {dataset: {guide: g.id}}, h('h3', {}, g.title),
      h('ol', {}, (g.steps || []).map((st) => h('li', {}, h('strong', {}, st.title), st.text ? ` — ${st.text}` : ''))))));
    const task = s.summary && s.summary.task;
    const pct = s.battery && Number.isFinite(s.battery.fraction) ? Math.round(100 * s.battery.fraction) : null;
    const card = (title, value, cls, hint) => h('div.card', {}, h('div.muted', {}, title),
      h(`div.value.${cls}`, {}, value), h('div.muted', {}, hint));
    fill(grid,
      card('Battery', pct === null ? '–' : `${pct} %`, pct === null ? '' : task && task.battery_low ? 'bad' : 'good',
        task && task.battery_low ? 'Low: tasks stop; take the robot to its charger.'
          : s.battery && s.battery.charging ? 'Charging.' : 'Charge of the robot.'),
      card('Network', s.link === 'connected' ? latencyText(s.latencyMs) : s.link,
        s.link === 'connected' ? latencyClass(s.latencyMs) : 'bad',
        s.link !== 'connected' ? 'Reconnecting: stay within Wi-Fi range.'
          : latencyClass(s.latencyMs) === 'good' ? 'Link to the robot and its round-trip time.'
            : 'Slow link: the robot answers late; come closer to the Wi-Fi or the robot.'),
      card('Emergency stop', s.estop === true ? 'PRESSED' : s.estop === false ? 'released' : '?',
        s.estop === true ? 'bad' : s.estop === false ? 'good' : '',
        s.estop === true ? 'Release the red button to run tasks.' : 'Robot can move when released.'),
      card('Current task', task && task.state !== 'IDLE' ? `${plainWords(task.task_type) || 'task'} ${plainWords(task.state)}`
        : task ? 'none' : '–', task && task.state !== 'IDLE' ? 'warn' : '',
      task && task.state !== 'IDLE' ? `${plainWords(task.message)} ${task.items ? `· ${task.items} items` : ''}`
        : 'The robot is free.'));
    const due = s.summary && s.summary.next_schedule;
    fill(next, due ? `Next scheduled inventory: ${due.zones.join(', ')} from ${due.start_zone}, ` +
      `${fmtDate(due.due)}.` : '');
  };
  app.status.addEventListener('change', render);
  render();
  const tile = (href, title, text, cls = '') => h(`a.tile${cls}`, {href}, title, h('small', {}, text));
  fill(root, h('h2', {}, `Hello ${app.session.username}`), help, grid, next,
    h('h3.spaced', {}, 'What do you want to do?'),
    h('div.tiles', {},
      tile('#/inventory', 'Inventory', 'Take stock of the zones, autonomously.'),
      tile('#/recognition', 'Recognition', 'Map a zone by driving the robot once.'),
      tile('#/reports', 'Reports', 'Past tasks and the maps of the zones.'),
      tile('#/guidelines', 'Guidelines', 'Every procedure, step by step.'),
      app.session.role === 'admin' ? tile('#/admin', 'Administration', 'Manual control, schedule, settings.') : null));
  return () => app.status.removeEventListener('change', render);
}
