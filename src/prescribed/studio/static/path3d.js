// prescribed studio: a flight's path in 3-D on a <canvas>, in an orthographic projection that
// dragging rotates. World axes x, y, z (m, z up); the view turns the world by the azimuth α
// about z, then tilts it by the elevation ε about the screen's horizontal axis:
//   x1 = x cos α − y sin α,  y1 = x sin α + y cos α,
//   screen right = x1,  screen up = z cos ε + y1 sin ε,
// one scale for every axis (metres look alike whichever way they point), fitted to the
// bounding sphere of what is drawn so that turning the view never rescales it.
"use strict";

const PATH_VIEW_MARGIN = 26;  // px (CSS) around the bounding sphere, for the labels
const RAD_PER_PX = 0.01;      // rad of rotation per CSS px dragged
const TICK_SPACING = 45;      // px (CSS) at least between an axis's tick labels

class PathView {
  // `holder`: the element the canvas goes in; `onView(view)`: called after a drag rotates.
  constructor(holder, onView) {
    this.canvas = document.createElement("canvas");
    this.canvas.className = "path3d";
    this.canvas.setAttribute("aria-label", "3-D path, drag to rotate");
    holder.append(this.canvas);
    this.view = { azimuth: -0.6, elevation: 0.5 };
    this.series = [];
    this.onView = onView;
    this.drag = null;
    this.canvas.addEventListener("pointerdown", (e) => {
      this.drag = { x: e.clientX, y: e.clientY };
      this.canvas.setPointerCapture(e.pointerId);
    });
    this.canvas.addEventListener("pointermove", (e) => {
      if (!this.drag) return;
      const dx = e.clientX - this.drag.x, dy = e.clientY - this.drag.y;
      this.drag = { x: e.clientX, y: e.clientY };
      this.rotate(dx * RAD_PER_PX, dy * RAD_PER_PX);
    });
    const end = (e) => {
      if (!this.drag) return;
      this.drag = null;
      if (this.canvas.hasPointerCapture(e.pointerId)) this.canvas.releasePointerCapture(e.pointerId);
    };
    this.canvas.addEventListener("pointerup", end);
    this.canvas.addEventListener("pointercancel", end);
    new ResizeObserver(() => this.draw()).observe(holder);
  }

  rotate(dAzimuth, dElevation) {
    const half = Math.PI / 2;
    this.view = { azimuth: this.view.azimuth + dAzimuth,
                  elevation: Math.max(-half, Math.min(half, this.view.elevation + dElevation)) };
    this.draw();
    if (this.onView) this.onView(this.view);
  }

  // `series`: [{ name, color, width, dash, x, y, z }] (null: a gap).
  setSeries(series) {
    this.series = series;
    this.draw();
  }

  bounds() {
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (const s of this.series) {
      const axes = [s.x, s.y, s.z];
      for (let i = 0; i < s.x.length; i++) {
        if (axes.some((a) => a[i] === null || !Number.isFinite(a[i]))) continue;
        axes.forEach((a, k) => { lo[k] = Math.min(lo[k], a[i]); hi[k] = Math.max(hi[k], a[i]); });
      }
    }
    if (!Number.isFinite(lo[0])) return null;
    const span = Math.max(...hi.map((h, k) => h - lo[k]), 1e-3);
    for (let k = 0; k < 3; k++) {  // a flat axis gets a tenth of the largest span
      const pad = Math.max(0, 0.1 * span - (hi[k] - lo[k])) / 2;
      lo[k] -= pad;
      hi[k] += pad;
    }
    return { lo, hi };
  }

  draw() {
    const canvas = this.canvas, ratio = window.devicePixelRatio || 1;
    const width = Math.max(200, canvas.clientWidth), height = Math.max(200, canvas.clientHeight);
    if (canvas.width !== Math.round(width * ratio)) canvas.width = Math.round(width * ratio);
    if (canvas.height !== Math.round(height * ratio)) canvas.height = Math.round(height * ratio);
    const ctx = canvas.getContext("2d");
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, width, height);
    const box = this.bounds();
    if (!box) return;
    const { lo, hi } = box;
    const centre = lo.map((l, k) => (l + hi[k]) / 2);
    const radius = Math.hypot(...hi.map((h, k) => (h - lo[k]) / 2));
    const scale = (Math.min(width, height) / 2 - PATH_VIEW_MARGIN) / radius;
    const ca = Math.cos(this.view.azimuth), sa = Math.sin(this.view.azimuth);
    const ce = Math.cos(this.view.elevation), se = Math.sin(this.view.elevation);
    const project = (x, y, z) => {
      const dx = x - centre[0], dy = y - centre[1], dz = z - centre[2];
      const x1 = dx * ca - dy * sa, y1 = dx * sa + dy * ca;
      return [width / 2 + scale * x1, height / 2 - scale * (dz * ce + y1 * se)];
    };
    this.drawBox(ctx, project, lo, hi);
    for (const s of this.series) this.drawSeries(ctx, project, s);
  }

  drawBox(ctx, project, lo, hi) {
    const corner = (bits) => [0, 1, 2].map((k) => (bits[k] ? hi[k] : lo[k]));
    ctx.lineWidth = 1;
    ctx.setLineDash([]);
    ctx.strokeStyle = "#e2e2e2";  // the bounding box, for depth
    for (let bits = 0; bits < 8; bits++) {
      for (let k = 0; k < 3; k++) {
        if (bits & (1 << k)) continue;
        const a = corner([bits & 1, bits & 2, bits & 4]);
        const b = corner([(bits | (1 << k)) & 1, (bits | (1 << k)) & 2, (bits | (1 << k)) & 4]);
        ctx.beginPath();
        ctx.moveTo(...project(...a));
        ctx.lineTo(...project(...b));
        ctx.stroke();
      }
    }
    ctx.font = "11px system-ui, sans-serif";
    ["x", "y", "z"].forEach((name, k) => {  // an axis along each edge from the low corner
      const from = lo.slice(), to = lo.slice();
      to[k] = hi[k];
      ctx.strokeStyle = ctx.fillStyle = "#333";
      ctx.beginPath();
      ctx.moveTo(...project(...from));
      ctx.lineTo(...project(...to));
      ctx.stroke();
      const [fx, fy] = project(...from), [tx, ty] = project(...to);
      const count = Math.floor(Math.hypot(tx - fx, ty - fy) / TICK_SPACING);  // ticks apart
      for (const v of count >= 1 ? niceTicks(lo[k], hi[k], Math.min(count, 5)) : []) {
        const at = lo.slice();
        at[k] = v;
        const [px, py] = project(...at);
        ctx.beginPath();
        ctx.arc(px, py, 1.5, 0, 2 * Math.PI);
        ctx.fill();
        ctx.fillText(formatTick(v), px + 3, py + (k === 2 ? 0 : 12));
      }
      const [ex, ey] = project(...to);
      ctx.font = "bold 12px system-ui, sans-serif";
      ctx.fillText(`${name} (m)`, ex + 6, ey - 6);
      ctx.font = "11px system-ui, sans-serif";
    });
  }

  drawSeries(ctx, project, s) {
    ctx.strokeStyle = s.color;
    ctx.lineWidth = s.width || 1.5;
    ctx.setLineDash(s.dash || []);
    ctx.beginPath();
    let open = false;
    for (let i = 0; i < s.x.length; i++) {
      const x = s.x[i], y = s.y[i], z = s.z[i];
      if (x === null || y === null || z === null) { open = false; continue; }
      const [px, py] = project(x, y, z);
      if (open) ctx.lineTo(px, py); else ctx.moveTo(px, py);
      open = true;
    }
    ctx.stroke();
    ctx.setLineDash([]);
  }
}

// About `count` round values (1, 2 or 5 × 10^k apart) in [lo, hi].
function niceTicks(lo, hi, count) {
  const raw = (hi - lo) / count;
  if (!(raw > 0)) return [lo];
  const power = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) {
    out.push(Math.abs(v) < 1e-9 * step ? 0 : v);
  }
  return out;
}

function formatTick(v) {
  return Number(v.toPrecision(6)).toString();
}
