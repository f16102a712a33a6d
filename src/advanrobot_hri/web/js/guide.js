// In-context guidance: a step list beside each procedure that marks where the user is and says what to do now.
// Table 4.3 of the thesis found the interface "intuitive and guides you" at 3.2 of 5: the procedure of §4.4.1
// is therefore shown at every step, not only in the Guidelines area.
import {fill, h} from './dom.js';

export class GuidePanel {
  /** steps: [{title, hint}]; `view` picks the matching procedure of /api/guidelines for the full text. */
  constructor(app, view, steps) {
    this.app = app;
    this.view = view;
    this.steps = steps;
    this.current = 0;
    this.extra = '';
    this.list = h('ol.steps');
    this.now = h('p.guide-now', {'aria-live': 'polite'});
    this.full = h('details.guide-full', {}, h('summary', {}, 'Full procedure'), h('div', {}, 'loading…'));
    // on a phone the guide sits above the procedure: the current step shows, the whole list folds away
    const wide = window.matchMedia && window.matchMedia('(min-width: 900px)').matches;
    this.el = h('aside.guide', {'aria-label': 'Step-by-step guide'}, h('h3', {}, 'Guide'), this.now,
      h('details.all-steps', {open: wide}, h('summary', {}, `All ${steps.length} steps`), this.list), this.full);
    this.render();
    app.guidelines().then((all) => this.renderFull(all)).catch((err) => {
      fill(this.full.lastChild, `Guidelines unavailable: ${err.message}`);
    });
  }

  /** Move to step `index`; `extra` adds a line about the situation (e.g. why the button is disabled). */
  set(index, extra = '') {
    this.current = Math.max(0, Math.min(index, this.steps.length - 1));
    this.extra = extra;
    this.render();
  }

  render() {
    fill(this.list, this.steps.map((s, i) => h(`li.${i < this.current ? 'done' : i === this.current ? 'current' : 'todo'}`,
      {'aria-current': i === this.current ? 'step' : null}, s.title)));
    const step = this.steps[this.current];
    fill(this.now, h('strong', {}, `Step ${this.current + 1} of ${this.steps.length}: `), step.hint,
      this.extra ? h('span.guide-extra', {}, ` ${this.extra}`) : null);
  }

  renderFull(all) {
    const match = (all || []).filter((g) => g.view === this.view || String(g.id).startsWith(this.view));
    if (!match.length) {
      fill(this.full.lastChild, 'See the Guidelines area for every procedure.');
      return;
    }
    fill(this.full.lastChild, match.map((g) => h('div', {}, h('h4', {}, g.title),
      h('ol', {}, (g.steps || []).map((s) => h('li', {}, h('strong', {}, s.title), s.text ? ` — ${s.text}` : ''))))));
  }
}
