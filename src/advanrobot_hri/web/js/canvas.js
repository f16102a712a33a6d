// Drawing on canvases: the live map (OccupancyGrid + robot pose + waypoints), a curve of items over time
// (like thesis Fig. 5.4), and camera frames (sensor_msgs/Image).

/** Yaw [rad] of a geometry_msgs/Quaternion. */
export function yawOf(q) {
  return Math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
}

/** Map frame [m] -> grid cell (column, row from the bottom); the grid origin is the lower-left cell's pose. */
export function worldToCell(info, x, y) {
  const o = info.origin.position;
  const yaw = yawOf(info.origin.orientation);
  const dx = x - o.x;
  const dy = y - o.y;
  const c = Math.cos(-yaw);
  const s = Math.sin(-yaw);
  return [(dx * c - dy * s) / info.resolution, (dx * s + dy * c) / info.resolution];
}

export class MapView {
  /** Keeps the latest grid, pose and path; draw() renders all three scaled to the canvas. */
  constructor(canvas) {
    this.canvas = canvas;
    this.grid = null;
    this.image = null;   // offscreen canvas of the grid at one pixel per cell
    this.pose = null;    // {x, y, yaw}
    this.path = [];      // [{x, y}]
    this.label = '';
  }

  setGrid(msg) {
    const {width, height} = msg.info;
    if (!width || !height || !msg.data || msg.data.length < width * height) return;
    const off = document.createElement('canvas');
    off.width = width;
    off.height = height;
    const ctx = off.getContext('2d');
    const img = ctx.createImageData(width, height);
    for (let row = 0; row < height; row += 1) {
      for (let col = 0; col < width; col += 1) {
        const v = msg.data[row * width + col];
        // unknown grey, free white, occupied black (map_server's convention), the rows flipped: y points up
        const shade = v < 0 ? 205 : 255 - Math.round(2.55 * Math.min(100, v));
        const k = 4 * ((height - 1 - row) * width + col);
        img.data[k] = img.data[k + 1] = img.data[k + 2] = shade;
        img.data[k + 3] = 255;
      }
    }
    ctx.putImageData(img, 0, 0);
    this.grid = msg;
    this.image = off;
    this.draw();
  }

  setPose(poseWithCov) {
    const p = poseWithCov.pose.pose;
    this.pose = {x: p.position.x, y: p.position.y, yaw: yawOf(p.orientation)};
    this.draw();
  }

  setPath(path) {
    this.path = (path.poses || []).map((ps) => ({x: ps.pose.position.x, y: ps.pose.position.y}));
    this.draw();
  }

  draw() {
    const cv = this.canvas;
    const ctx = cv.getContext('2d');
    const dpr = window.devicePixelRatio || 1;
    const cssW = cv.clientWidth || 360;
    const cssH = cv.clientHeight || 260;
    if (cv.width !== Math.round(cssW * dpr)) { cv.width = Math.round(cssW * dpr); cv.height = Math.round(cssH * dpr); }
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = '#cdcdcd';
    ctx.fillRect(0, 0, cssW, cssH);
    if (!this.grid) {
      ctx.fillStyle = '#333';
      ctx.font = '14px sans-serif';
      ctx.fillText('waiting for the map…', 12, 24);
      return;
    }
    const {width, height} = this.grid.info;
    const scale = Math.min(cssW / width, cssH / height);
    const ox = (cssW - width * scale) / 2;
    const oy = (cssH - height * scale) / 2;
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(this.image, ox, oy, width * scale, height * scale);
    const toPx = (x, y) => {
      const [c, r] = worldToCell(this.grid.info, x, y);
      return [ox + c * scale, oy + (height - r) * scale];
    };
    if (this.path.length) {  // interest points linked by straight lines (thesis Fig. 4.12b)
      ctx.strokeStyle = '#1565c0';
      ctx.lineWidth = 2;
      ctx.beginPath();
      this.path.forEach((p, i) => { const [u, v] = toPx(p.x, p.y); if (i) ctx.lineTo(u, v); else ctx.moveTo(u, v); });
      ctx.stroke();
      ctx.fillStyle = '#1565c0';
      for (const p of this.path) { const [u, v] = toPx(p.x, p.y); ctx.beginPath(); ctx.arc(u, v, 3.5, 0, 7); ctx.fill(); }
    }
    if (this.pose) {
      const [u, v] = toPx(this.pose.x, this.pose.y);
      const r = Math.max(6, 0.3 / this.grid.info.resolution * scale);
      ctx.save();
      ctx.translate(u, v);
      ctx.rotate(-this.pose.yaw);  // canvas y points down
      ctx.fillStyle = '#d32f2f';
      ctx.beginPath();
      ctx.moveTo(r * 1.4, 0);
      ctx.lineTo(-r, r * 0.8);
      ctx.lineTo(-r, -r * 0.8);
      ctx.closePath();
      ctx.fill();
      ctx.restore();
    }
    if (this.label) {
      ctx.fillStyle = 'rgba(255,255,255,.85)';
      ctx.fillRect(6, 6, ctx.measureText(this.label).width + 16, 22);
      ctx.fillStyle = '#222';
      ctx.font = '13px sans-serif';
      ctx.fillText(this.label, 14, 21);
    }
  }
}

/** A line chart of [[t_s, items], ...]: items identified over time (thesis Fig. 5.4). */
export function drawCurve(canvas, points, {xLabel = 'time [s]', yLabel = 'items'} = {}) {
  const ctx = canvas.getContext('2d');
  const dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth || 360;
  const hgt = canvas.clientHeight || 200;
  canvas.width = Math.round(w * dpr);
  canvas.height = Math.round(hgt * dpr);
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, w, hgt);
  const left = 46;
  const bottom = hgt - 30;
  const top = 10;
  const right = w - 10;
  ctx.strokeStyle = '#888';
  ctx.lineWidth = 1;
  ctx.beginPath();
  ctx.moveTo(left, top);
  ctx.lineTo(left, bottom);
  ctx.lineTo(right, bottom);
  ctx.stroke();
  ctx.fillStyle = '#444';
  ctx.font = '12px sans-serif';
  ctx.fillText(xLabel, right - ctx.measureText(xLabel).width, hgt - 6);
  ctx.save();
  ctx.translate(12, (top + bottom) / 2 + ctx.measureText(yLabel).width / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.fillText(yLabel, 0, 0);
  ctx.restore();
  if (!points || !points.length) {
    ctx.fillText('no items yet', left + 10, (top + bottom) / 2);
    return;
  }
  const tMax = Math.max(1, ...points.map((p) => p[0]));
  const nMax = Math.max(1, ...points.map((p) => p[1]));
  ctx.fillText(String(nMax), 4 + 22 - ctx.measureText(String(nMax)).width / 2, top + 10);
  ctx.fillText('0', left - 12, bottom);
  const tText = `${Math.round(tMax)}`;
  ctx.fillText(tText, right - ctx.measureText(tText).width, bottom + 14);
  ctx.strokeStyle = '#2e7d32';
  ctx.lineWidth = 2;
  ctx.beginPath();
  points.forEach(([t, n], i) => {
    const u = left + (t / tMax) * (right - left);
    const v = bottom - (n / nMax) * (bottom - top);
    if (i) ctx.lineTo(u, v); else ctx.moveTo(u, v);
  });
  ctx.stroke();
}

function base64ToBytes(data) {
  if (typeof data !== 'string') return Uint8Array.from(data);
  const bin = atob(data);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i += 1) out[i] = bin.charCodeAt(i);
  return out;
}

/** Draw a sensor_msgs/Image (rgb8, bgr8, mono8; uint8[] data base64 as rosbridge sends it). False if unsupported. */
export function drawImage(canvas, msg) {
  const {width, height, encoding, step} = msg;
  const channels = {rgb8: 3, bgr8: 3, rgba8: 4, bgra8: 4, mono8: 1}[encoding];
  if (!channels || !width || !height) return false;
  const bytes = base64ToBytes(msg.data);
  canvas.width = width;
  canvas.height = height;
  const ctx = canvas.getContext('2d');
  const img = ctx.createImageData(width, height);
  const bgr = encoding.startsWith('bgr');
  for (let row = 0; row < height; row += 1) {
    for (let col = 0; col < width; col += 1) {
      const i = row * step + col * channels;
      const k = 4 * (row * width + col);
      if (channels === 1) {
        img.data[k] = img.data[k + 1] = img.data[k + 2] = bytes[i];
      } else {
        img.data[k] = bytes[bgr ? i + 2 : i];
        img.data[k + 1] = bytes[i + 1];
        img.data[k + 2] = bytes[bgr ? i : i + 2];
      }
      img.data[k + 3] = 255;
    }
  }
  ctx.putImageData(img, 0, 0);
  return true;
}
