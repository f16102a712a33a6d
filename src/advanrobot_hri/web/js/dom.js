// Small DOM helpers. Text is always set through textContent, so server messages can never inject markup.

/** h('button.primary', {onclick: f, disabled: true}, 'Start') -> an element. */
export function h(spec, attrs = {}, ...children) {
  const [tag, ...classes] = spec.split('.');
  const el = document.createElement(tag || 'div');
  if (classes.length) el.className = classes.join(' ');
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === undefined || value === null || value === false) continue;
    if (key.startsWith('on') && typeof value === 'function') el.addEventListener(key.slice(2), value);
    else if (key === 'dataset') Object.assign(el.dataset, value);
    else if (key in el && typeof value !== 'string') el[key] = value;
    else el.setAttribute(key, value === true ? '' : String(value));
  }
  append(el, children);
  return el;
}

export function append(el, children) {
  for (const child of children.flat(Infinity)) {
    if (child === undefined || child === null || child === false) continue;
    el.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return el;
}

/** Replace the children of `el`. */
export function fill(el, ...children) {
  el.replaceChildren();
  return append(el, children);
}

/** A message line: kind is 'info', 'ok', 'warn' or 'error'. role=alert for errors so screen readers say it. */
export function notice(kind, text) {
  return h(`p.notice.${kind}`, {role: kind === 'error' ? 'alert' : 'status'}, text);
}

export function fmtDuration(seconds) {
  if (seconds === null || seconds === undefined || !Number.isFinite(Number(seconds))) return '–';
  const s = Math.max(0, Math.round(Number(seconds)));
  const hh = Math.floor(s / 3600);
  const mm = Math.floor((s % 3600) / 60);
  const ss = s % 60;
  return hh ? `${hh} h ${String(mm).padStart(2, '0')} min` : mm ? `${mm} min ${String(ss).padStart(2, '0')} s` : `${ss} s`;
}

/** A sideways-scrolling box (a table on a phone) says so when its content is wider than it: no hidden overflow. */
export function scrollHint(wrap) {
  const check = () => {
    const wide = wrap.scrollWidth > wrap.clientWidth + 1;
    let hint = wrap.previousElementSibling && wrap.previousElementSibling.classList.contains('scroll-hint')
      ? wrap.previousElementSibling : null;
    if (wide && !hint && wrap.parentNode) {
      hint = h('p.scroll-hint.muted', {dataset: {test: 'scroll-hint'}}, 'Swipe sideways for more columns →');
      wrap.parentNode.insertBefore(hint, wrap);
    } else if (!wide && hint) {
      hint.remove();
    }
  };
  requestAnimationFrame(check);
  return check;
}

/** Unix seconds (or ISO text) -> local date and time. A date before 2001 is a simulated clock's seconds since its
 * start (a task recorded without its wall-clock start), not a date: shown as unknown, never as 1970. */
export function fmtDate(value) {
  if (value === null || value === undefined || value === '') return '–';
  const d = typeof value === 'number' ? new Date(value * 1000) : new Date(value);
  if (Number.isNaN(d.getTime())) return String(value);
  return d.getUTCFullYear() < 2001 ? 'date unknown' : d.toLocaleString();
}
