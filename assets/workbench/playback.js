// Playback of a plan's timed trajectories: robots as discs of their true radius at time t,
// waiting robots marked, communication links within range, a short trail, and the relay
// suggested while the communication graph is split.

import { svg } from './dom.js';

const TRAIL_SECONDS = 3;
const MAX_LINKS = 5000;

/**
 * In `points` sorted by time (a trajectory, a λ2 history), the index of the last one with
 * `point.t <= t`: the start of the segment holding `t` (-1 before the first point).
 */
function segmentAt(points, t) {
  let low = 0;
  let high = points.length - 1;
  if (high < 0 || t < points[0].t) return -1;
  while (low < high) {
    const middle = (low + high + 1) >> 1;
    if (points[middle].t <= t) low = middle;
    else high = middle - 1;
  }
  return low;
}

/**
 * The position at `t` as the server defines it: linear between consecutive timed points, the
 * first point before the trajectory starts, the last after it ends.
 */
export function positionAt(trajectory, t) {
  const i = segmentAt(trajectory, t);
  if (i < 0) return [trajectory[0].x, trajectory[0].y];
  const a = trajectory[i];
  const b = trajectory[i + 1];
  if (!b || b.t <= a.t) return [a.x, a.y];
  const f = (t - a.t) / (b.t - a.t);
  return [a.x + f * (b.x - a.x), a.y + f * (b.y - a.y)];
}

/** Whether the robot is waiting at `t`: inside a segment that starts and ends at one place. */
export function isWaiting(trajectory, t) {
  const i = segmentAt(trajectory, t);
  const a = trajectory[i];
  const b = trajectory[i + 1];
  return Boolean(a && b && b.t > a.t && a.x === b.x && a.y === b.y);
}

/** The trail from `t - TRAIL_SECONDS` to `t` as SVG path data. */
function trailPath(trajectory, t) {
  const from = t - TRAIL_SECONDS;
  const points = [positionAt(trajectory, from)];
  for (const point of trajectory) {
    if (point.t > from && point.t < t) points.push([point.x, point.y]);
  }
  points.push(positionAt(trajectory, t));
  return `M${points.map((p) => `${p[0]} ${p[1]}`).join('L')}`;
}

export class Playback {
  /** `controls`: the play button, speed select, time slider and time output. */
  constructor(map, controls) {
    this.map = map;
    this.controls = controls;
    this.robots = [];
    this.history = [];
    this.relays = [];
    this.range = 0;
    this.t = 0;
    this.end = 0;
    this.playing = false;
    this.lastFrame = null;
    this.timeListeners = [];
    controls.play.addEventListener('click', () => this.toggle());
    controls.slider.addEventListener('input', () => this.seek(Number(controls.slider.value)));
    this.clear();
  }

  onTime(listener) {
    this.timeListeners.push(listener);
  }

  /**
   * Shows `result`'s trajectories; `robots` are the scenario's robots (radius), `colours` each
   * robot id's colour, `range` the communication range the plan was made with.
   */
  load(result, robots, colours, range) {
    const radius = new Map(robots.map((robot) => [robot.id, Number(robot.radius) || 0]));
    this.range = range;
    this.robots = result.robots
      .filter((plan) => plan.trajectory.length > 0)
      .map((plan) => ({
        id: plan.id,
        trajectory: plan.trajectory,
        radius: radius.get(plan.id) ?? 0,
        trail: svg('path', { class: 'trail', stroke: colours.get(plan.id) }),
        disc: svg('circle', { class: 'disc', fill: colours.get(plan.id), 'data-robot': plan.id }),
      }));
    this.history = result.lambda2_history;
    this.relays = result.relay_suggestions;
    this.links = svg('path', { class: 'links' });
    this.relay = svg('path', { class: 'relay' });
    this.map.draw('playback', this.links, this.relay, ...this.robots.map((r) => r.trail), ...this.robots.map((r) => r.disc));
    this.end = Math.max(result.summary.makespan, ...this.robots.map((r) => r.trajectory[r.trajectory.length - 1].t));
    this.controls.slider.max = String(this.end);
    this.controls.slider.step = String(Math.max(this.end / 1000, 0.001));
    this.setEnabled(true);
    this.pause();
    this.seek(0);
  }

  /** Marks robot `id`'s disc (none: null). */
  choose(id) {
    for (const robot of this.robots) robot.disc.classList.toggle('chosen', robot.id === id);
  }

  clear() {
    this.pause();
    this.robots = [];
    this.map.draw('playback');
    this.setEnabled(false);
    this.controls.time.textContent = '';
  }

  setEnabled(enabled) {
    for (const control of [this.controls.play, this.controls.slider]) control.disabled = !enabled;
  }

  toggle() {
    if (this.playing) this.pause();
    else this.play();
  }

  play() {
    if (this.robots.length === 0) return;
    if (this.t >= this.end) this.seek(0);
    this.playing = true;
    this.controls.play.textContent = 'Pause';
    this.lastFrame = null;
    requestAnimationFrame((now) => this.frame(now));
  }

  pause() {
    this.playing = false;
    this.controls.play.textContent = 'Play';
  }

  frame(now) {
    if (!this.playing) return;
    if (this.lastFrame !== null) {
      const speed = Number(this.controls.speed.value) || 1;
      this.seek(Math.min(this.end, this.t + ((now - this.lastFrame) / 1000) * speed));
    }
    this.lastFrame = now;
    if (this.t >= this.end) this.pause();
    else requestAnimationFrame((next) => this.frame(next));
  }

  /** Moves to time `t` (seconds, clamped to the plan) and redraws. */
  seek(t) {
    this.t = Math.min(Math.max(t, 0), this.end);
    this.controls.slider.value = String(this.t);
    this.draw();
    const waiting = this.robots.filter((robot) => isWaiting(robot.trajectory, this.t)).length;
    const sample = this.lambda2Sample();
    this.controls.time.textContent = [
      `t = ${this.t.toFixed(2)} s / ${this.end.toFixed(2)} s`,
      `${waiting} waiting`,
      sample ? `λ2 = ${sample.lambda2.toFixed(3)} (${sample.components} component${sample.components === 1 ? '' : 's'})` : '',
    ]
      .filter(Boolean)
      .join(' · ');
    for (const listener of this.timeListeners) listener(this.t);
  }

  /** Redraws at the current time (also after a zoom: marker sizes are in pixels). */
  draw() {
    if (this.robots.length === 0) return;
    const positions = this.robots.map((robot) => positionAt(robot.trajectory, this.t));
    this.robots.forEach((robot, i) => {
      const [x, y] = positions[i];
      robot.disc.setAttribute('cx', x);
      robot.disc.setAttribute('cy', y);
      robot.disc.setAttribute('r', Math.max(robot.radius, this.map.px(3)));
      robot.disc.classList.toggle('waiting', isWaiting(robot.trajectory, this.t));
      robot.trail.setAttribute('d', trailPath(robot.trajectory, this.t));
    });
    const links = [];
    for (let i = 0; i < positions.length && links.length < MAX_LINKS; i += 1) {
      for (let j = i + 1; j < positions.length; j += 1) {
        const [a, b] = [positions[i], positions[j]];
        if (Math.hypot(a[0] - b[0], a[1] - b[1]) <= this.range) links.push(`M${a[0]} ${a[1]}L${b[0]} ${b[1]}`);
      }
    }
    this.links.setAttribute('d', links.join(''));
    this.relay.setAttribute('d', this.relayPath(positions));
  }

  /** The λ2 history's latest sample at or before the current time (undefined before it). */
  lambda2Sample() {
    return this.history[segmentAt(this.history, this.t)];
  }

  /**
   * The link of the relay suggestion for the split going on at the current time (the latest
   * suggestion at or before it, while the last λ2 sample says the graph has several components).
   */
  relayPath(positions) {
    const sample = this.lambda2Sample();
    if (!sample || sample.components < 2) return '';
    const suggestion = this.relays.findLast((relay) => relay.t <= this.t);
    if (!suggestion) return '';
    const [a, b] = suggestion.robots.map((id) => positions[this.robots.findIndex((robot) => robot.id === id)]);
    return a && b ? `M${a[0]} ${a[1]}L${b[0]} ${b[1]}` : '';
  }
}
