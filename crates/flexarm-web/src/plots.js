// The page's pictures: time plots (uPlot, vendored: assets/vendor/README.md),
// the motion preview's tip paths, and the arm in 3D. Plain script, no build step.
'use strict';

const COLOURS = ['#c33', '#36c', '#393', '#c80', '#939', '#099', '#666', '#a52'];

// A time plot in `element`: `series` is [{label, colour, dashed}]; data is
// [times, ...values] as uPlot takes it. uPlot draws at most a point per
// pixel column's min and max, so every sample is kept and none is lost to
// the drawing.
class TimePlot {
  constructor(element, series, width = 390, height = 210) {
    this.element = element;
    this.series = series;
    this.width = width;
    this.height = height;
    this.plot = null;
    this.draws = 0;
  }

  // Replaces the series (and the plot) when they change.
  reset(series) {
    this.series = series;
    if (this.plot) { this.plot.destroy(); this.plot = null; }
    this.element.textContent = '';
  }

  set(data) {
    if (!this.plot) {
      const opts = {
        width: this.width, height: this.height,
        scales: { x: { time: false } },
        legend: { show: this.series.length <= 8 },
        cursor: { drag: { x: true, y: false } },
        series: [{ label: 't (s)' }, ...this.series.map((s, i) => ({
          label: s.label, stroke: s.colour || COLOURS[i % COLOURS.length], width: 1,
          dash: s.dashed ? [5, 3] : undefined, points: { show: false },
        }))],
      };
      this.plot = new uPlot(opts, data, this.element);
    } else {
      this.plot.setData(data);
    }
    this.draws += 1;
  }
}

// The tip path `points` ([[x, y, z]] m) projected on axes `a`, `b` (0 x, 1 y, 2 z) in `canvas`.
function drawPath(canvas, points, a, b, failedAt) {
  const g = canvas.getContext('2d');
  g.clearRect(0, 0, canvas.width, canvas.height);
  if (points.length === 0) return;
  const xs = points.map((p) => p[a]), ys = points.map((p) => p[b]);
  const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  const span = Math.max(x1 - x0, y1 - y0, 0.05) * 1.15;
  const [cx, cy] = [(x0 + x1) / 2, (y0 + y1) / 2];
  const scale = Math.min(canvas.width, canvas.height) / span;
  const px = (x) => canvas.width / 2 + (x - cx) * scale, py = (y) => canvas.height / 2 - (y - cy) * scale;
  g.strokeStyle = '#36c';
  g.beginPath();
  points.forEach((p, k) => (k === 0 ? g.moveTo(px(p[a]), py(p[b])) : g.lineTo(px(p[a]), py(p[b]))));
  g.stroke();
  g.fillStyle = '#393';
  g.fillRect(px(xs[0]) - 3, py(ys[0]) - 3, 6, 6);
  if (failedAt) {
    g.fillStyle = '#c00';
    g.beginPath(); g.arc(px(failedAt[a]), py(failedAt[b]), 5, 0, 2 * Math.PI); g.fill();
  }
  g.fillStyle = '#555';
  g.font = '11px sans-serif';
  g.fillText(`${(span / 1.15).toFixed(2)} m across`, 4, canvas.height - 4);
}

// The arm in 3D (docs/conventions.md §1: the base frame, z up): the base
// column, the upper arm and the forearm, from the server's points
// (flexarm_model::arm_points: the shoulder, the elbow and the tip, rigid
// and deflected by the controller's estimate) with each point's deflection
// drawn `exaggeration` times larger, or, without points, the rigid arm at
// joint angles θ (rad, model convention) from the link lengths. Seen from
// an azimuth and elevation a drag turns.
class ArmView {
  constructor(canvas, upperM, foreM) {
    this.canvas = canvas;
    this.l2 = upperM; this.l3 = foreM;
    this.azimuth = -0.6; this.elevation = 0.35;
    this.exaggeration = 5;
    this.last = null;
    let from = null;
    canvas.onpointerdown = (e) => { from = [e.clientX, e.clientY, this.azimuth, this.elevation]; };
    window.addEventListener('pointerup', () => { from = null; });
    canvas.onpointermove = (e) => {
      if (!from) return;
      this.azimuth = from[2] - (e.clientX - from[0]) / 100;
      this.elevation = Math.max(-1.4, Math.min(1.4, from[3] + (e.clientY - from[1]) / 100));
      this.redraw();
    };
  }

  redraw() { if (this.last) this.draw(...this.last); }

  // The rigid arm's points at θ.
  rigid(theta) {
    const [t1, t2, t3] = theta;
    const [c1, s1] = [Math.cos(t1), Math.sin(t1)];
    const elbow = [c1 * Math.cos(t2) * this.l2, s1 * Math.cos(t2) * this.l2, Math.sin(t2) * this.l2];
    const tip = [0, 1, 2].map((i) => elbow[i] + [c1 * Math.cos(t2 + t3), s1 * Math.cos(t2 + t3), Math.sin(t2 + t3)][i] * this.l3);
    return { shoulder_m: [0, 0, 0], elbow_rigid_m: elbow, elbow_m: elbow, tip_rigid_m: tip, tip_m: tip, deflected: false };
  }

  draw(theta, points) {
    this.last = [theta, points];
    const p = points || this.rigid(theta);
    const k = this.exaggeration;
    const shown = (rigid, bent) => rigid.map((r, i) => r + k * (bent[i] - r));
    const [elbow, tip] = [shown(p.elbow_rigid_m, p.elbow_m), shown(p.tip_rigid_m, p.tip_m)];
    const g = this.canvas.getContext('2d');
    const [w, h] = [this.canvas.width, this.canvas.height];
    g.clearRect(0, 0, w, h);
    const [ca, sa, ce, se] = [Math.cos(this.azimuth), Math.sin(this.azimuth), Math.cos(this.elevation), Math.sin(this.elevation)];
    const scale = Math.min(w, h) / (2.3 * (this.l2 + this.l3));
    const project = (q) => {
      const x = ca * q[0] - sa * q[1];
      const depth = sa * q[0] + ca * q[1];
      return [w / 2 + x * scale, h * 0.62 - (ce * q[2] - se * depth) * scale];
    };
    const line = (a, b, colour, width) => {
      const [u, v] = [project(a), project(b)];
      g.strokeStyle = colour; g.lineWidth = width;
      g.beginPath(); g.moveTo(u[0], u[1]); g.lineTo(v[0], v[1]); g.stroke();
    };
    // The floor's axes, 0.5 m: x red, y green; the base column below the shoulder.
    line([0, 0, -0.6], [0.5, 0, -0.6], '#e88', 1);
    line([0, 0, -0.6], [0, 0.5, -0.6], '#8c8', 1);
    line([0, 0, -0.6], [0, 0, 0], '#777', 6);
    if (p.deflected) {
      // The rigid arm, thin, under the deflected one.
      line(p.shoulder_m, p.elbow_rigid_m, '#bbb', 2);
      line(p.elbow_rigid_m, p.tip_rigid_m, '#bbb', 2);
    }
    line(p.shoulder_m, elbow, '#36c', 5);
    line(elbow, tip, '#c33', 4);
    g.lineWidth = 1;
    g.fillStyle = '#555'; g.font = '11px sans-serif';
    g.fillText(p.deflected ? `deflection ×${k} (the controller's estimate)` : 'rigid: no estimate of the deflection', 4, h - 4);
  }
}
