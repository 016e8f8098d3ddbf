// A fleet manager's day on one map: every robot reserves its route, and then, at random, replaces
// a reservation before it departs, cancels one, completes one (the robot arrived) or reserves its
// way back. Every request carries an Idempotency-Key and, when keys are on, its fleet's API key.
// At the end the active reservations are listed and checked pairwise: no two may come closer
// than their radii plus the separation margin at any instant (exact closest approach of the
// piecewise-linear trajectories, in lib/common.js).
//
//   loadtests/run.sh loadtests/reservations.js                    # 100 robots on 500 racks
//   VUS=16 DURATION=2m loadtests/run.sh loadtests/reservations.js
//
// Environment: BASE_URL, SCENARIO (default: the scenario run.sh writes, else
// ../examples/warehouse-500.json), VUS (4), DURATION (30s), P99_MS (1000), API_KEYS,
// MARGIN (0.1, the default separation_margin, metres).

import http from 'k6/http';
import { check, fail } from 'k6';
import exec from 'k6/execution';
import { Counter } from 'k6/metrics';
import {
  BASE_URL,
  FLEETS,
  honourRetryAfter,
  idempotencyKey,
  loadScenario,
  params,
  registerMap,
  reservationBody,
  separationViolations,
} from './lib/common.js';

const scenario = loadScenario('../examples/warehouse-500.json');
const MARGIN = Number(__ENV.MARGIN || 0.1);

const granted = new Counter('reservations_granted');
const conflicts = new Counter('reservations_conflicted');

export const options = {
  vus: Number(__ENV.VUS || 4),
  duration: __ENV.DURATION || '30s',
  thresholds: {
    http_req_failed: ['rate<0.01'],
    'http_req_duration{name:POST reservation}': [`p(99)<${__ENV.P99_MS || 1000}`],
    reservations_granted: [`rate>${__ENV.MIN_GRANTED_PER_S || 1}`],
    checks: ['rate>0.99'],
  },
};

export function setup() {
  return { mapId: registerMap(scenario.workspace) };
}

/**
 * What one VU knows of its robots: where each stands (its start, or its goal once it got there),
 * and its active reservation, if any. With `partitions` at least the test's number of VUs, a VU
 * owns the robots `i` with `i % partitions == (VU - 1) % partitions`, so no two VUs drive one robot.
 */
const robots = [];

function ownRobots(partitions) {
  if (robots.length === 0) {
    scenario.robots.forEach((robot, index) => {
      if (index % partitions === (exec.vu.idInTest - 1) % partitions) {
        robots.push({ robot, fleet: FLEETS[index % FLEETS.length], atGoal: false, active: null });
      }
    });
  }
  return robots;
}

function reserve(mapId, state) {
  const { robot } = state;
  const [start, goal] = state.atGoal ? [robot.goal, robot.start] : [robot.start, robot.goal];
  const departAt = new Date(Date.now() + 2000 + Math.random() * 20000);
  const response = http.post(
    `${BASE_URL}/v1/maps/${mapId}/reservations`,
    reservationBody(state.fleet, Object.assign({}, robot, { start, goal }), departAt, 30),
    params('POST reservation', state.fleet, { 'Idempotency-Key': idempotencyKey('reserve') }),
  );
  if (honourRetryAfter(response)) {
    return;
  }
  if (response.status === 409) {
    conflicts.add(1);
    check(response, {
      'conflict: names its blockers': (r) => {
        const blocking = r.json('blocking');
        return Array.isArray(blocking) && blocking.length > 0 && blocking.every((b) => b.id && b.fleet && b.robot);
      },
    });
    return;
  }
  if (check(response, { 'reserve: 201': (r) => r.status === 201 })) {
    granted.add(1);
    state.active = { id: response.json('id'), departAt: departAt.getTime(), toGoal: !state.atGoal };
  }
}

function end(state, how) {
  const url = how === 'cancel' ? `${BASE_URL}/v1/reservations/${state.active.id}` : `${BASE_URL}/v1/reservations/${state.active.id}/complete`;
  const tag = how === 'cancel' ? 'DELETE reservation' : 'POST complete';
  const request = params(tag, state.fleet, { 'Idempotency-Key': idempotencyKey(how) });
  const response = how === 'cancel' ? http.del(url, null, request) : http.post(url, null, request);
  if (honourRetryAfter(response)) {
    return;
  }
  // 409: it expired in the meantime; it is no longer active either way.
  check(response, { [`${how}: 200 or already ended`]: (r) => r.status === 200 || r.status === 409 });
  if (how === 'complete') {
    // Completed now, or expired after the robot arrived and held its goal: it is there.
    state.atGoal = state.active.toGoal;
  }
  state.active = null;
}

/** One step of the fleet manager: reserve, replace, cancel or complete one of this VU's robots. */
export function fleetManagerStep(mapId, partitions) {
  const mine = ownRobots(partitions);
  if (mine.length === 0) {
    return;
  }
  const state = mine[__ITER % mine.length];
  if (state.active === null) {
    reserve(mapId, state);
  } else if (state.active.departAt > Date.now() + 1000) {
    // Not yet departed, so the robot stands at its start: replace the reservation or cancel it.
    if (Math.random() < 0.7) {
      reserve(mapId, state);
    } else {
      end(state, 'cancel');
    }
  } else {
    end(state, 'complete');
  }
}

export default function (data) {
  fleetManagerStep(data.mapId, options.vus);
}

/** Lists the map's active reservations and fails the test when two come too close. */
export function checkSeparation(mapId) {
  const response = http.get(`${BASE_URL}/v1/maps/${mapId}/reservations`, params('GET reservations', FLEETS[0]));
  if (response.status !== 200) {
    fail(`listing the reservations: ${response.status} ${response.body}`);
  }
  const active = response.json('reservations');
  const violations = separationViolations(active, MARGIN, 1e-6);
  console.log(`${active.length} active reservations, ${violations.length} pairs closer than radii + ${MARGIN} m`);
  check(violations, { 'active reservations keep apart': (v) => v.length === 0 });
  if (violations.length > 0) {
    fail(`reservations too close: ${JSON.stringify(violations.slice(0, 5))}`);
  }
}

export function teardown(data) {
  checkSeparation(data.mapId);
}
