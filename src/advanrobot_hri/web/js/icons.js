// Status icons as inline SVG (no icon font or emoji: headless and older phones may lack them).
const NS = 'http://www.w3.org/2000/svg';
const PATHS = {
  battery: 'M3 7h15v10H3z M18 10h3v4h-3',
  network: 'M2 9a15 15 0 0 1 20 0 M5 12.5a10 10 0 0 1 14 0 M8.5 16a5 5 0 0 1 7 0 M12 19.5v.01',
  estop: 'M8 3h8l5 5v8l-5 5H8l-5-5V8z M8 12h8',
  task: 'M6 8h12v9H6z M12 4v4 M9 12h.01 M15 12h.01 M4 17h16',
};

export function icon(name) {
  const svg = document.createElementNS(NS, 'svg');
  svg.setAttribute('viewBox', '0 0 24 24');
  svg.setAttribute('class', 'svg-icon');
  svg.setAttribute('aria-hidden', 'true');
  const path = document.createElementNS(NS, 'path');
  path.setAttribute('d', PATHS[name]);
  svg.append(path);
  return svg;
}
