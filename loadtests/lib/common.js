// Shared helpers of the k6 scripts: where the server is, API keys, request bodies, how a 503 is
// handled, and the independent separation check of reserved trajectories.
//
// Environment (all optional):
//   BASE_URL   the server, loopback only (default http://127.0.0.1:8080)
//   API_KEYS   fleet:key pairs, comma separated, as the server's FLEETPLAN_API_KEYS
//   SCENARIO   a scenario file in the CLI's format (path relative to the script, or absolute)

import http from 'k6/http';
import { sleep } from 'k6';
import { Counter } from 'k6/metrics';

/** The server under test. Load tests only ever target this machine. */
export const BASE_URL = loopbackOnly(__ENV.BASE_URL || 'http://127.0.0.1:8080');

function loopbackOnly(url) {
  const match = /^http:\/\/(127\.\d+\.\d+\.\d+|localhost|\[::1\])(:\d+)?\/?$/.exec(url);
  if (!match) {
    throw new Error(`BASE_URL ${url}: only plain http on a loopback address is load-tested`);
  }
  return url.replace(/\/$/, '');
}

/** `fleet -> key` from API_KEYS (`alpha:KEY,beta:KEY`); empty when keys are off. */
export const KEYS = Object.fromEntries(
  (__ENV.API_KEYS || '')
    .split(',')
    .map((pair) => pair.trim())
    .filter((pair) => pair.includes(':'))
    .map((pair) => [pair.slice(0, pair.indexOf(':')), pair.slice(pair.indexOf(':') + 1)]),
);

/** The fleets requests act for: those with keys, or two open ones. */
export const FLEETS = Object.keys(KEYS).length > 0 ? Object.keys(KEYS) : ['alpha', 'beta'];

/** Answers that are not failures: shedding (503) is counted on its own, conflicts are expected. */
export const EXPECTED = http.expectedStatuses({ min: 200, max: 299 }, 409, 503);

/** 503 answers (load shedding: the server is saturated and says when to come back). */
export const shed = new Counter('shed_503');

/** JSON request parameters, with the fleet's key when there is one. */
export function params(tag, fleet, extraHeaders) {
  const headers = Object.assign({ 'Content-Type': 'application/json' }, extraHeaders || {});
  if (fleet && KEYS[fleet]) {
    headers.Authorization = `Bearer ${KEYS[fleet]}`;
  }
  return { headers, tags: { name: tag }, responseCallback: EXPECTED };
}

/** Sleeps for a 503's Retry-After (1 s when missing, at most 10 s); true when it was a 503. */
export function honourRetryAfter(response) {
  if (response.status !== 503) {
    return false;
  }
  shed.add(1);
  const seconds = Number(response.headers['Retry-After']);
  sleep(Number.isFinite(seconds) && seconds > 0 ? Math.min(seconds, 10) : 1);
  return true;
}

/** Reads a scenario file (init stage only, as k6's `open` requires). */
export function loadScenario(defaultPath) {
  return JSON.parse(open(__ENV.SCENARIO || defaultPath));
}

/** Registers `workspace` (any fleet's key may) and returns its map id; throws otherwise. */
export function registerMap(workspace) {
  const response = http.post(`${BASE_URL}/v1/maps`, JSON.stringify(workspace), params('POST /v1/maps', FLEETS[0]));
  if (response.status !== 201 && response.status !== 200) {
    throw new Error(`registering the map: ${response.status} ${response.body}`);
  }
  return response.json('map_id');
}

/** A `POST /v1/plan` body for `robots` on the registered map. */
export function planBody(mapId, robots, algorithm, parameters) {
  return JSON.stringify({ map_id: mapId, robots, algorithm, parameters: parameters || {}, deadline_ms: 2000 });
}

/** A `POST /v1/maps/{id}/reservations` body. */
export function reservationBody(fleet, robot, departAt, holdAtGoal) {
  return JSON.stringify({
    fleet,
    robot,
    algorithm: 'mrpp',
    depart_at: departAt.toISOString(),
    hold_at_goal: holdAtGoal,
    deadline_ms: 2000,
  });
}

/** An idempotency key unique to this VU, iteration and attempt. */
export function idempotencyKey(purpose) {
  return `${purpose}-${__VU}-${__ITER}-${Math.random().toString(36).slice(2, 10)}`;
}

/** Seconds since the epoch of an RFC 3339 instant, keeping its microseconds (Date keeps ms). */
export function epochSeconds(instant) {
  const match = /^(.*?)(\.\d+)?(Z|[+-]\d\d:\d\d)$/.exec(instant);
  if (!match) {
    return Date.parse(instant) / 1000;
  }
  return Date.parse(match[1] + match[3]) / 1000 + (match[2] ? Number(match[2]) : 0);
}

/**
 * The space-time of a reservation as constant-velocity pieces `{t0, t1, x0, y0, x1, y1}` in
 * seconds since the epoch: parked at its start from creation to departure, its trajectory, parked
 * at its goal until it expires or is released.
 */
export function pieces(reservation) {
  const depart = epochSeconds(reservation.depart_at);
  const points = reservation.trajectory.map((p) => ({ t: depart + p.t, x: p.x, y: p.y }));
  const end = epochSeconds(reservation.released_at || reservation.expires_at);
  const first = points[0];
  const last = points[points.length - 1];
  const result = [{ t0: epochSeconds(reservation.created_at), t1: first.t, x0: first.x, y0: first.y, x1: first.x, y1: first.y }];
  for (let i = 1; i < points.length; i += 1) {
    const a = points[i - 1];
    const b = points[i];
    result.push({ t0: a.t, t1: b.t, x0: a.x, y0: a.y, x1: b.x, y1: b.y });
  }
  result.push({ t0: last.t, t1: end, x0: last.x, y0: last.y, x1: last.x, y1: last.y });
  return result.filter((piece) => piece.t1 > piece.t0);
}

function at(piece, t) {
  const f = piece.t1 > piece.t0 ? (t - piece.t0) / (piece.t1 - piece.t0) : 0;
  return [piece.x0 + f * (piece.x1 - piece.x0), piece.y0 + f * (piece.y1 - piece.y0)];
}

/** Smallest centre distance of two pieces over their common time, exactly (relative motion is linear). */
function closest(a, b) {
  const t0 = Math.max(a.t0, b.t0);
  const t1 = Math.min(a.t1, b.t1);
  if (t1 < t0) {
    return Infinity;
  }
  const [ax0, ay0] = at(a, t0);
  const [bx0, by0] = at(b, t0);
  const [ax1, ay1] = at(a, t1);
  const [bx1, by1] = at(b, t1);
  const dx = ax0 - bx0;
  const dy = ay0 - by0;
  const vx = ax1 - bx1 - dx;
  const vy = ay1 - by1 - dy;
  const vv = vx * vx + vy * vy;
  const s = vv > 0 ? Math.min(1, Math.max(0, -(dx * vx + dy * vy) / vv)) : 0;
  return Math.hypot(dx + s * vx, dy + s * vy);
}

/**
 * Pairs of reservations whose discs come closer than both radii plus `margin` (metres) at some
 * instant, each as `{a, b, gap}`; `tolerance` metres absorbs the rounding of printed numbers.
 */
export function separationViolations(reservations, margin, tolerance) {
  const all = reservations.map((r) => {
    const own = pieces(r);
    const xs = own.flatMap((p) => [p.x0, p.x1]);
    const ys = own.flatMap((p) => [p.y0, p.y1]);
    const box = [Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys)];
    return { id: r.id, radius: r.robot.radius, pieces: own, box };
  });
  const violations = [];
  for (let i = 0; i < all.length; i += 1) {
    for (let j = i + 1; j < all.length; j += 1) {
      const [a, b] = [all[i], all[j]];
      const required = a.radius + b.radius + margin - tolerance;
      const apart =
        a.box[0] - b.box[2] > required || b.box[0] - a.box[2] > required ||
        a.box[1] - b.box[3] > required || b.box[1] - a.box[3] > required;
      if (apart) {
        continue;
      }
      // Both piece lists are in time order: walk them together over their common instants.
      let smallest = Infinity;
      let k = 0;
      let l = 0;
      while (k < a.pieces.length && l < b.pieces.length) {
        smallest = Math.min(smallest, closest(a.pieces[k], b.pieces[l]));
        if (a.pieces[k].t1 < b.pieces[l].t1) {
          k += 1;
        } else {
          l += 1;
        }
      }
      if (smallest < required) {
        violations.push({ a: a.id, b: b.id, gap: smallest - a.radius - b.radius });
      }
    }
  }
  return violations;
}
