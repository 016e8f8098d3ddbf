// Soak: planning at a constant arrival rate, map reads at a constant arrival rate and a fleet
// manager's reservations with a ramping number of VUs, all on one registered map, at once.
//
//   loadtests/run.sh loadtests/mixed.js                      # 60 s
//   DURATION=30m PLAN_RATE=20 loadtests/run.sh loadtests/mixed.js
//
// Environment: BASE_URL, SCENARIO (default ../examples/warehouse-500.json), DURATION (60s),
// PLAN_RATE (plans/s, 5), READ_RATE (map reads/s, 10), RESERVERS (peak reservation VUs, 4),
// PLAN_ROBOTS (largest fleet of one plan, 8), PLAN_VUS (8), P95_MS, P99_MS, API_KEYS, MARGIN.

import http from 'k6/http';
import { check } from 'k6';
import { BASE_URL, FLEETS, honourRetryAfter, loadScenario, params, registerMap } from './lib/common.js';
import { planOnce } from './plan.js';
import { checkSeparation, fleetManagerStep } from './reservations.js';

const scenario = loadScenario('../examples/warehouse-500.json');
const duration = __ENV.DURATION || '60s';
const durationSeconds = Number(duration.replace(/[a-z]+$/, '')) * ({ s: 1, m: 60, h: 3600 }[duration.replace(/^[\d.]+/, '')] || 1);
const reservers = Number(__ENV.RESERVERS || 4);
const planVus = Number(__ENV.PLAN_VUS || 8);
const readVus = 4;

export const options = {
  scenarios: {
    plans: {
      executor: 'constant-arrival-rate',
      exec: 'plans',
      rate: Number(__ENV.PLAN_RATE || 5),
      timeUnit: '1s',
      duration,
      preAllocatedVUs: planVus,
      maxVUs: planVus,
    },
    reads: {
      executor: 'constant-arrival-rate',
      exec: 'reads',
      rate: Number(__ENV.READ_RATE || 10),
      timeUnit: '1s',
      duration,
      preAllocatedVUs: readVus,
      maxVUs: readVus,
    },
    reservations: {
      executor: 'ramping-vus',
      exec: 'reservations',
      startVUs: 1,
      stages: [
        { duration: `${Math.max(1, Math.round(durationSeconds / 3))}s`, target: reservers },
        { duration: `${Math.max(1, Math.round(durationSeconds / 3))}s`, target: reservers },
        { duration: `${Math.max(1, Math.round(durationSeconds / 3))}s`, target: 1 },
      ],
    },
  },
  thresholds: {
    http_req_failed: ['rate<0.01'],
    'http_req_duration{name:POST /v1/plan}': [`p(95)<${__ENV.P95_MS || 500}`],
    'http_req_duration{name:POST reservation}': [`p(99)<${__ENV.P99_MS || 1000}`],
    'http_req_duration{name:GET map}': [`p(99)<${__ENV.P99_MS || 1000}`],
    checks: ['rate>0.99'],
  },
};

export function setup() {
  return { mapId: registerMap(scenario.workspace) };
}

export function plans(data) {
  planOnce(data.mapId);
}

/** The map and its visibility graph for the fleet's radius, as a dashboard reads them. */
export function reads(data) {
  const radius = scenario.robots[0].radius;
  const map = http.get(`${BASE_URL}/v1/maps/${data.mapId}`, params('GET map', FLEETS[0]));
  const graph = http.get(`${BASE_URL}/v1/maps/${data.mapId}/graph?radius=${radius}`, params('GET map graph', FLEETS[0]));
  if (honourRetryAfter(graph)) {
    return;
  }
  check(map, { 'map: 200': (r) => r.status === 200 });
  check(graph, { 'graph: 200 with vertices': (r) => r.status === 200 && r.json('vertices').length > 0 });
}

export function reservations(data) {
  // Partitions: every VU this test may run, so reservation VUs never share a robot.
  fleetManagerStep(data.mapId, planVus + readVus + reservers + 1);
}

export function teardown(data) {
  checkSeparation(data.mapId);
}
