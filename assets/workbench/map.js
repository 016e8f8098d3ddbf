// The map: an SVG whose layers are drawn in world coordinates (metres, y up) through one
// transform; wheel zoom about the cursor, pan by dragging the background, a scale bar.

import { svg } from './dom.js';

const LAYERS = ['floor', 'grid', 'outlines', 'paths', 'scenario', 'reservations', 'playback', 'draft'];
const CLICK_SLOP_PX = 4;
const MIN_SCALE = 1e-3;
const MAX_SCALE = 1e5;

export class MapView {
  constructor(element) {
    this.element = element;
    this.scale = 50; // pixels per metre
    this.centre = [5, 5]; // world point at the middle of the view
    this.viewListeners = [];
    this.backgroundClick = () => {};
    this.hover = () => {};
    this.world = svg('g', { class: 'world' });
    this.layers = {};
    for (const name of LAYERS) {
      this.layers[name] = svg('g', { class: `layer-${name}` });
      this.world.append(this.layers[name]);
    }
    this.scaleBar = svg('g', { class: 'scale-bar' });
    element.append(svg('rect', { class: 'background', x: 0, y: 0, width: '100%', height: '100%' }), this.world, this.scaleBar);
    element.addEventListener('wheel', (event) => this.zoomAt(event), { passive: false });
    element.addEventListener('pointerdown', (event) => this.startPan(event));
    element.addEventListener('pointermove', (event) => this.hover(this.toWorld(event)));
    new ResizeObserver(() => this.applyTransform()).observe(element);
  }

  /** Calls `listener` after every zoom, pan or resize. */
  onViewChange(listener) {
    this.viewListeners.push(listener);
  }

  /** `pixels` screen pixels in metres at the current zoom. */
  px(pixels) {
    return pixels / this.scale;
  }

  size() {
    const box = this.element.getBoundingClientRect();
    return [box.width || 1, box.height || 1];
  }

  /** The world point under a mouse or pointer event. */
  toWorld(event) {
    const box = this.element.getBoundingClientRect();
    const [width, height] = this.size();
    return [
      this.centre[0] + (event.clientX - box.left - width / 2) / this.scale,
      this.centre[1] - (event.clientY - box.top - height / 2) / this.scale,
    ];
  }

  /** Shows all of `bounds` ({min, max}) with a margin. */
  fit(bounds) {
    const [width, height] = this.size();
    const spanX = Math.max(bounds.max[0] - bounds.min[0], 1e-6);
    const spanY = Math.max(bounds.max[1] - bounds.min[1], 1e-6);
    this.scale = clamp(0.92 * Math.min(width / spanX, height / spanY), MIN_SCALE, MAX_SCALE);
    this.centre = [(bounds.min[0] + bounds.max[0]) / 2, (bounds.min[1] + bounds.max[1]) / 2];
    this.applyTransform();
  }

  applyTransform() {
    const [width, height] = this.size();
    const s = this.scale;
    const tx = width / 2 - this.centre[0] * s;
    const ty = height / 2 + this.centre[1] * s;
    this.world.setAttribute('transform', `matrix(${s} 0 0 ${-s} ${tx} ${ty})`);
    this.drawScaleBar(height);
    for (const listener of this.viewListeners) listener();
  }

  zoomAt(event) {
    event.preventDefault();
    const before = this.toWorld(event);
    const factor = Math.exp(-event.deltaY * (event.deltaMode === 1 ? 0.05 : 0.0015));
    this.scale = clamp(this.scale * factor, MIN_SCALE, MAX_SCALE);
    const after = this.toWorld(event);
    this.centre = [this.centre[0] + before[0] - after[0], this.centre[1] + before[1] - after[1]];
    this.applyTransform();
  }

  /** A press on the background: a drag pans, a click (no movement) goes to `backgroundClick`. */
  startPan(event) {
    if (event.button !== 0 || event.defaultPrevented) return;
    const start = [event.clientX, event.clientY];
    const centre = [...this.centre];
    let panning = false;
    const move = (moved) => {
      const dx = moved.clientX - start[0];
      const dy = moved.clientY - start[1];
      if (!panning && Math.hypot(dx, dy) < CLICK_SLOP_PX) return;
      panning = true;
      this.element.classList.add('panning');
      this.centre = [centre[0] - dx / this.scale, centre[1] + dy / this.scale];
      this.applyTransform();
    };
    const up = (released) => {
      window.removeEventListener('pointermove', move);
      window.removeEventListener('pointerup', up);
      this.element.classList.remove('panning');
      if (!panning) this.backgroundClick(this.toWorld(released), released);
    };
    window.addEventListener('pointermove', move);
    window.addEventListener('pointerup', up);
  }

  /** A bar of a round length (1, 2 or 5 × 10^k m) about 100 px long, bottom left. */
  drawScaleBar(height) {
    const target = 100 / this.scale;
    const power = 10 ** Math.floor(Math.log10(target));
    const metres = [5, 2, 1].map((m) => m * power).find((m) => m <= target) ?? power;
    const length = metres * this.scale;
    const x = 16;
    const y = height - 18;
    const label = metres >= 1 ? `${metres} m` : `${Math.round(metres * 1000)} mm`;
    this.scaleBar.replaceChildren(
      svg('path', { d: `M${x} ${y - 5}V${y}H${x + length}V${y - 5}` }),
      svg('text', { x: x + length / 2, y: y - 8, 'text-anchor': 'middle' }, label),
    );
  }

  /** Replaces the content of layer `name`. */
  draw(name, ...nodes) {
    this.layers[name].replaceChildren(...nodes);
  }

  /** A grid of `step` metres over `bounds`. */
  drawGrid(bounds, step, visible) {
    if (!visible || !(step > 0)) {
      this.draw('grid');
      return;
    }
    const lines = [];
    const count = (bounds.max[0] - bounds.min[0]) / step + (bounds.max[1] - bounds.min[1]) / step;
    if (count <= 2000) {
      for (let x = Math.ceil(bounds.min[0] / step) * step; x <= bounds.max[0]; x += step) {
        lines.push(`M${x} ${bounds.min[1]}V${bounds.max[1]}`);
      }
      for (let y = Math.ceil(bounds.min[1] / step) * step; y <= bounds.max[1]; y += step) {
        lines.push(`M${bounds.min[0]} ${y}H${bounds.max[0]}`);
      }
    }
    this.draw('grid', svg('path', { class: 'grid', d: lines.join('') }));
  }
}

/** The SVG path data of a closed polygon. */
export function polygonPath(vertices) {
  return vertices.length === 0 ? '' : `M${vertices.map((v) => `${v[0]} ${v[1]}`).join('L')}Z`;
}

/** Text at world point `at`, upright and `sizePx` pixels high whatever the zoom. */
export function label(map, at, text, sizePx = 11, attributes = {}) {
  return svg(
    'text',
    {
      ...attributes,
      transform: `translate(${at[0]} ${at[1]}) scale(${map.px(1)} ${-map.px(1)})`,
      'font-size': sizePx,
    },
    text,
  );
}

/**
 * Where to put the labels of marked points so that they do not cover one another: for each item
 * `{ at, clearance, text }` (a world point, the metres around it its mark covers, the label's
 * text), in order, the first of eight places around the mark whose box (estimated from the text
 * length at `sizePx`) meets no label placed before and no box of `avoid` (`[x0, y0, x1, y1]`,
 * metres: the other marks); when every place meets something, the one that covers least. Greedy,
 * like most map labelling. Returns each label's baseline start, world coordinates.
 */
export function placeLabels(map, items, avoid = [], sizePx = 11) {
  const placed = [];
  const height = map.px(sizePx);
  return items.map((item) => {
    const width = map.px(sizePx * LABEL_WIDTH_PER_CHAR * String(item.text).length);
    const r = item.clearance + map.px(2);
    const d = r * Math.SQRT1_2;
    const [x, y] = item.at;
    const corners = [
      [x + d, y + d],
      [x + d, y - d - height],
      [x - d - width, y + d],
      [x - d - width, y - d - height],
      [x + r, y - height / 2],
      [x - r - width, y - height / 2],
      [x - width / 2, y + r],
      [x - width / 2, y - r - height],
    ];
    let best = null;
    for (const [x0, y0] of corners) {
      const box = [x0, y0, x0 + width, y0 + height];
      const own = (other) => other[0] <= x && other[2] >= x && other[1] <= y && other[3] >= y;
      const covered = [...placed, ...avoid.filter((other) => !own(other))].reduce((sum, other) => sum + overlap(box, other), 0);
      if (best === null || covered < best.covered) best = { box, covered };
      if (covered === 0) break;
    }
    placed.push(best.box);
    return [best.box[0], best.box[1]];
  });
}

/** Average width of a label character, in font sizes (sans-serif digits and capitals). */
const LABEL_WIDTH_PER_CHAR = 0.62;

function overlap(a, b) {
  const width = Math.min(a[2], b[2]) - Math.max(a[0], b[0]);
  const height = Math.min(a[3], b[3]) - Math.max(a[1], b[1]);
  return width > 0 && height > 0 ? width * height : 0;
}

function clamp(value, low, high) {
  return Math.min(high, Math.max(low, value));
}
