// Guidelines (thesis §4.4): the procedures, step by step, from /api/guidelines.
import {fill, h, notice} from '../dom.js';

export function mount(app, root, [focus] = []) {
  const list = h('div', {}, notice('info', 'Loading the guidelines…'));
  fill(root, h('h2', {}, 'Guidelines'),
    h('p.muted', {}, 'Each procedure is also shown beside its view, with the step you are at highlighted.'), list);
  app.guidelines().then((all) => {
    if (!all.length) { fill(list, notice('warn', 'No guidelines on this robot.')); return; }
    fill(list, all.map((g) => h('details.card', {id: `guide-${g.id}`, open: focus ? focus === g.id : false},
      h('summary', {}, h('strong', {}, g.title), g.view ? h('span.muted', {}, ` · ${g.view}`) : null),
      h('ol', {}, (g.steps || []).map((s) => h('li', {}, h('strong', {}, s.title), h('div', {}, s.text || '')))),
      g.view && g.view !== 'guidelines' ? h('a', {href: `#/${g.view}`}, `Go to ${g.view}`) : null)));
  }).catch((err) => fill(list, notice('error', `Could not load the guidelines: ${err.message}`)));
  return null;
}
