// The reservations of a registered map, live: each active reservation's trajectory on the
// map (the part already driven greyed), its robot at the current time, and a list; refreshed
// every second. Times are the reservations' RFC 3339 instants against this browser's clock.

import { ApiProblem, getJson } from './api.js';
import { el, fmt, robotColour, svg } from './dom.js';
import { positionAt } from './playback.js';

const REFRESH_MS = 1000;
const KEY_STORAGE = 'fleetplan.apiKey';

/** The API key of this tab (session storage only: it is gone when the tab closes). */
export const apiKey = {
  get: () => sessionStorage.getItem(KEY_STORAGE) ?? '',
  set: (key) => (key ? sessionStorage.setItem(KEY_STORAGE, key) : sessionStorage.removeItem(KEY_STORAGE)),
};

/** A reservation's timed points in seconds of the Unix epoch, with where it waits before and after. */
function timeline(reservation) {
  const points = reservation.trajectory.map((p) => ({ t: Date.parse(p.at) / 1000, x: p.x, y: p.y }));
  const [sx, sy] = reservation.robot.start;
  const [gx, gy] = reservation.robot.goal;
  return [
    { t: Date.parse(reservation.created_at) / 1000, x: sx, y: sy },
    ...points,
    { t: Date.parse(reservation.expires_at) / 1000, x: gx, y: gy },
  ];
}

export class ReservationsView {
  /** `list` is where the table goes, `report(message, kind)` shows the status. */
  constructor(map, list, report) {
    this.map = map;
    this.list = list;
    this.report = report;
    this.mapId = null;
    this.reservations = [];
    this.timer = null;
  }

  get active() {
    return this.mapId !== null;
  }

  start(mapId) {
    this.stop();
    this.mapId = mapId;
    this.refresh();
    this.timer = setInterval(() => this.refresh(), REFRESH_MS);
    requestAnimationFrame(() => this.frame());
  }

  stop() {
    clearInterval(this.timer);
    this.mapId = null;
    this.reservations = [];
    this.map.draw('reservations');
    this.list.replaceChildren();
  }

  async refresh() {
    const mapId = this.mapId;
    const key = apiKey.get();
    try {
      const answer = await getJson(`/v1/maps/${encodeURIComponent(mapId)}/reservations`, key ? { Authorization: `Bearer ${key}` } : {});
      if (mapId !== this.mapId) return;
      this.reservations = answer.reservations.map((reservation) => ({ reservation, points: timeline(reservation) }));
      this.renderList();
    } catch (error) {
      if (mapId !== this.mapId) return;
      this.stop();
      this.report(error instanceof ApiProblem ? error.summary() : `Cannot reach the server: ${error.message}`, 'error');
    }
  }

  frame() {
    if (!this.active) return;
    this.draw(Date.now() / 1000);
    requestAnimationFrame(() => this.frame());
  }

  /** The reservations at `now` (seconds of the Unix epoch): driven part grey, robots as discs. */
  draw(now) {
    const nodes = [];
    this.reservations.forEach(({ reservation, points }, index) => {
      const colour = robotColour(index);
      const at = positionAt(points, now);
      const driven = points.filter((p) => p.t <= now).map((p) => [p.x, p.y]);
      const ahead = points.filter((p) => p.t > now).map((p) => [p.x, p.y]);
      const line = (list) => `M${list.map((p) => `${p[0]} ${p[1]}`).join('L')}`;
      nodes.push(
        svg('path', { class: 'reserved-past', d: line([...driven, at]) }),
        svg('path', { class: 'reserved-ahead', d: line([at, ...ahead]), stroke: colour }),
        svg('circle', { class: 'disc', cx: at[0], cy: at[1], r: Math.max(reservation.robot.radius ?? 0, this.map.px(3)), fill: colour }),
      );
    });
    this.map.draw('reservations', ...nodes);
  }

  renderList() {
    const time = (iso) => new Date(iso).toLocaleTimeString();
    const rows = this.reservations.map(({ reservation: r }, index) =>
      el(
        'tr',
        {},
        el('td', {}, el('span', { class: 'swatch', style: `background: ${robotColour(index)}` }), r.fleet),
        el('td', {}, r.robot.id),
        el('td', {}, r.status),
        el('td', {}, time(r.depart_at)),
        el('td', {}, time(r.arrival_at)),
        el('td', {}, time(r.expires_at)),
        el('td', { class: 'number' }, fmt(r.length)),
      ),
    );
    this.list.replaceChildren(
      el('h3', {}, `Reservations of map ${this.mapId} (${rows.length} active, refreshed every second)`),
      el(
        'table',
        {},
        el('thead', {}, el('tr', {}, ['fleet', 'robot', 'status', 'departs', 'arrives', 'expires', 'length (m)'].map((h) => el('th', {}, h)))),
        el('tbody', {}, rows),
      ),
    );
  }
}
