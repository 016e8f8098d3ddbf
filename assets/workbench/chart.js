// λ2(t), the algebraic connectivity of the communication graph, as a hand-drawn SVG chart: the
// history, the `lambda_min` line, the spans below it shaded, and a cursor bound to playback time.

import { svg } from './dom.js';

const WIDTH = 800;
const HEIGHT = 170;
const PAD = { left: 44, right: 12, top: 12, bottom: 26 };
const NO_PLAN = 'Plan a fleet of two or more robots to see λ2(t).';

/** About `count` round tick values covering [0, max]. */
function ticks(max, count) {
  const raw = max / count;
  const power = 10 ** Math.floor(Math.log10(raw || 1));
  const step = [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw) ?? power;
  const values = [];
  for (let v = 0; v <= max + step * 1e-9; v += step) values.push(Number(v.toFixed(9)));
  return values;
}

export class Lambda2Chart {
  /** `seek(t)` is called when the user clicks or drags on the chart. */
  constructor(element, seek) {
    this.element = element;
    this.seek = seek;
    this.end = 0;
    element.setAttribute('viewBox', `0 0 ${WIDTH} ${HEIGHT}`);
    this.cursor = svg('line', { class: 'cursor', y1: PAD.top, y2: HEIGHT - PAD.bottom });
    element.addEventListener('pointerdown', (event) => {
      if (this.end <= 0) return;
      element.setPointerCapture(event.pointerId);
      this.seekTo(event);
      const move = (moving) => this.seekTo(moving);
      const up = () => {
        element.removeEventListener('pointermove', move);
        element.removeEventListener('pointerup', up);
      };
      element.addEventListener('pointermove', move);
      element.addEventListener('pointerup', up);
    });
    this.clear();
  }

  x(t) {
    return PAD.left + (t / this.end) * (WIDTH - PAD.left - PAD.right);
  }

  y(value) {
    return HEIGHT - PAD.bottom - (value / this.top) * (HEIGHT - PAD.top - PAD.bottom);
  }

  seekTo(event) {
    const box = this.element.getBoundingClientRect();
    const scale = WIDTH / box.width;
    const x = (event.clientX - box.left) * scale;
    this.seek(((x - PAD.left) / (WIDTH - PAD.left - PAD.right)) * this.end);
  }

  clear(message = NO_PLAN) {
    this.end = 0;
    this.element.replaceChildren(svg('text', { class: 'empty', x: WIDTH / 2, y: HEIGHT / 2, 'text-anchor': 'middle' }, message));
  }

  /** Draws `result`'s λ2 history up to `end` seconds with the threshold `lambdaMin`. */
  show(result, end, lambdaMin) {
    const history = result.lambda2_history;
    if (history.length === 0 || !(end > 0)) {
      this.clear('No λ2 history (fewer than two robots, or lambda2_history: none).');
      return;
    }
    this.end = end;
    this.top = Math.max(lambdaMin, ...history.map((p) => p.lambda2)) * 1.1 || 1;
    const nodes = [];
    for (const span of result.lambda2_below_minimum) {
      nodes.push(
        svg('rect', {
          class: 'below',
          x: this.x(span.start),
          y: PAD.top,
          width: Math.max(this.x(span.end) - this.x(span.start), 1),
          height: HEIGHT - PAD.top - PAD.bottom,
        }),
      );
    }
    for (const t of ticks(end, 8)) {
      nodes.push(svg('line', { class: 'tick', x1: this.x(t), x2: this.x(t), y1: HEIGHT - PAD.bottom, y2: HEIGHT - PAD.bottom + 4 }));
      nodes.push(svg('text', { x: this.x(t), y: HEIGHT - 8, 'text-anchor': 'middle' }, `${t}`));
    }
    for (const v of ticks(this.top, 4)) {
      nodes.push(svg('line', { class: 'gridline', x1: PAD.left, x2: WIDTH - PAD.right, y1: this.y(v), y2: this.y(v) }));
      nodes.push(svg('text', { x: PAD.left - 6, y: this.y(v) + 4, 'text-anchor': 'end' }, `${v}`));
    }
    const line = history.map((p, i) => `${i === 0 ? 'M' : 'L'}${this.x(p.t)} ${this.y(p.lambda2)}`).join('');
    nodes.push(
      svg('path', { class: 'axis', d: `M${PAD.left} ${PAD.top}V${HEIGHT - PAD.bottom}H${WIDTH - PAD.right}` }),
      svg('line', { class: 'minimum', x1: PAD.left, x2: WIDTH - PAD.right, y1: this.y(lambdaMin), y2: this.y(lambdaMin) }),
      svg('text', { class: 'minimum-label', x: WIDTH - PAD.right - 4, y: this.y(lambdaMin) - 4, 'text-anchor': 'end' }, `lambda_min = ${lambdaMin}`),
      svg('path', { class: 'lambda2', d: line }),
      svg('text', { x: 6, y: PAD.top + 4 }, 'λ2'),
      svg('text', { x: WIDTH - PAD.right, y: HEIGHT - PAD.bottom - 4, 'text-anchor': 'end' }, 't (s)'),
      this.cursor,
    );
    this.element.replaceChildren(...nodes);
    this.moveCursor(0);
  }

  moveCursor(t) {
    if (this.end <= 0) return;
    const x = this.x(Math.min(Math.max(t, 0), this.end));
    this.cursor.setAttribute('x1', x);
    this.cursor.setAttribute('x2', x);
  }
}
