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

// The arm in 3D from its joint angles (rad, model convention,
// docs/conventions.md §1-2): the base column, the upper arm (l2) and the
// forearm (l3) in the base frame, z up, seen from azimuth/elevation that a
// drag turns. `deflection_m` ([dy, dz] of the tip across the forearm, when
// an estimate exists) is drawn `exaggeration` times larger.
class ArmView {
  constructor(canvas, upperM, foreM) {
    this.canvas = canvas;
    this.l2 = upperM; this.l3 = foreM;
    this.azimuth = -0.6; this.elevation = 0.35;
    this.exaggeration = 20;
    this.last = null;
    let from = null;
    canvas.onpointerdown = (e) => { from = [e.clientX, e.clientY, this.azimuth, this.elevation]; };
    window.addEventListener('pointerup', () => { from = null; });
    canvas.onpointermove = (e) => {
      if (!from) return;
      this.azimuth = from[2] - (e.clientX - from[0]) / 100;
      this.elevation = Math.max(-1.4, Math.min(1.4, from[3] + (e.clientY - from[1]) / 100));
      if (this.last) this.draw(...this.last);
    };
  }

  draw(theta, deflectionM) {
    this.last = [theta, deflectionM];
    const [t1, t2, t3] = theta;
    const [c1, s1] = [Math.cos(t1), Math.sin(t1)];
    const elbow = [c1 * Math.cos(t2) * this.l2, s1 * Math.cos(t2) * this.l2, Math.sin(t2) * this.l2];
    const fore = [c1 * Math.cos(t2 + t3), s1 * Math.cos(t2 + t3), Math.sin(t2 + t3)];
    const tip = elbow.map((e, i) => e + fore[i] * this.l3);
    let bent = null;
    if (deflectionM) {
      // y across the forearm in the horizontal plane, z across it upwards (the forearm's frame).
      const y = [-s1, c1, 0];
      const z = [-c1 * Math.sin(t2 + t3), -s1 * Math.sin(t2 + t3), Math.cos(t2 + t3)];
      bent = tip.map((p, i) => p + this.exaggeration * (deflectionM[0] * y[i] + deflectionM[1] * z[i]));
    }
    const g = this.canvas.getContext('2d');
    const [w, h] = [this.canvas.width, this.canvas.height];
    g.clearRect(0, 0, w, h);
    const [ca, sa, ce, se] = [Math.cos(this.azimuth), Math.sin(this.azimuth), Math.cos(this.elevation), Math.sin(this.elevation)];
    const scale = Math.min(w, h) / (2.3 * (this.l2 + this.l3));
    const project = (p) => {
      const x = ca * p[0] - sa * p[1];
      const depth = sa * p[0] + ca * p[1];
      const up = ce * p[2] - se * depth;
      return [w / 2 + x * scale, h * 0.62 - up * scale];
    };
    const line = (a, b, colour, width) => {
      const [p, q] = [project(a), project(b)];
      g.strokeStyle = colour; g.lineWidth = width;
      g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q[0], q[1]); g.stroke();
    };
    // The floor's axes, 0.5 m long: x red, y green; the base column below the shoulder.
    line([0, 0, -0.6], [0.5, 0, -0.6], '#e88', 1);
    line([0, 0, -0.6], [0, 0.5, -0.6], '#8c8', 1);
    line([0, 0, -0.6], [0, 0, 0], '#777', 6);
    line([0, 0, 0], elbow, '#36c', 5);
    line(elbow, tip, bent ? '#bbb' : '#c33', bent ? 2 : 4);
    if (bent) {
      // The forearm bent: a quadratic from the elbow, tangent to the rigid line there.
      const mid = elbow.map((e, i) => (e + tip[i]) / 2);
      const [p, m, q] = [project(elbow), project(mid), project(bent)];
      g.strokeStyle = '#c33'; g.lineWidth = 4;
      g.beginPath(); g.moveTo(p[0], p[1]); g.quadraticCurveTo(m[0], m[1], q[0], q[1]); g.stroke();
    }
    g.lineWidth = 1;
  }
}
