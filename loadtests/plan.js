// Planning load: virtual users post `POST /v1/plan` on a registered map (by `map_id`, so the
// server's graph cache answers) with a mix of algorithms and fleet sizes, and check every answer.
//
//   loadtests/run.sh loadtests/plan.js                       # 8 VUs for 30 s on the paper map
//   VUS=64 DURATION=60s loadtests/run.sh loadtests/plan.js
//   k6 run -e BASE_URL=http://127.0.0.1:8080 loadtests/plan.js   # a server of your own
//
// Environment: BASE_URL, SCENARIO (default ../examples/paper.json), VUS (8), DURATION (30s),
// ALGORITHMS (the mix, default mrpp,mrpp,ca,oca), FLEET_SIZE (robots per plan, default 1 .. all in
// turn), PLAN_ROBOTS (largest fleet of one plan, default 8), P95_MS (250) and P99_MS (1000) for the
// latency thresholds, API_KEYS when keys are on.

import http from 'k6/http';
import { check } from 'k6';
import { Rate, Trend } from 'k6/metrics';
import { BASE_URL, FLEETS, honourRetryAfter, loadScenario, params, planBody, registerMap } from './lib/common.js';

const scenario = loadScenario('../examples/paper.json');

/** Answers in which every robot was planned and no conflict was reported. */
const plansPlanned = new Rate('plans_planned');
/** The server's own planning time, ms: graph build (0 on a cache hit), searches and coordination. */
const serverPlanningMs = new Trend('server_planning_ms', true);

export const options = {
  vus: Number(__ENV.VUS || 8),
  duration: __ENV.DURATION || '30s',
  thresholds: {
    http_req_failed: ['rate<0.01'],
    'http_req_duration{name:POST /v1/plan}': [`p(95)<${__ENV.P95_MS || 250}`, `p(99)<${__ENV.P99_MS || 1000}`],
    plans_planned: ['rate>0.99'],
    checks: ['rate>0.99'],
  },
};

/** The algorithms in the mix: ALGORITHMS (comma separated), else MRPP twice as often as each baseline. */
const ALGORITHMS = (__ENV.ALGORITHMS || 'mrpp,mrpp,ca,oca').split(',');

export function setup() {
  return { mapId: registerMap(scenario.workspace) };
}

/** Largest fleet of one plan: the scenario's first PLAN_ROBOTS robots (default 8). */
const MAX_FLEET = Math.max(1, Math.min(scenario.robots.length, Number(__ENV.PLAN_ROBOTS || 8)));

/** FLEET_SIZE: every plan has exactly this many robots (default: sizes 1 .. MAX_FLEET in turn). */
const FLEET_SIZE = __ENV.FLEET_SIZE ? Math.min(MAX_FLEET, Number(__ENV.FLEET_SIZE)) : 0;

/** One plan of 1 .. MAX_FLEET robots with one of the algorithms, checked. */
export function planOnce(mapId) {
  const algorithm = ALGORITHMS[(__ITER + __VU) % ALGORITHMS.length];
  const size = FLEET_SIZE || 1 + ((__ITER * 7 + __VU) % MAX_FLEET);
  const robots = scenario.robots.slice(0, size);
  const response = http.post(
    `${BASE_URL}/v1/plan`,
    planBody(mapId, robots, algorithm, scenario.parameters),
    params('POST /v1/plan', FLEETS[0]),
  );
  if (honourRetryAfter(response)) {
    return;
  }
  const ok = check(response, {
    'plan: status 200': (r) => r.status === 200,
    'plan: one result per robot': (r) => r.status === 200 && r.json('robots').length === size,
  });
  if (!ok) {
    plansPlanned.add(false);
    return;
  }
  const body = response.json();
  const allPlanned = body.robots.every((robot) => robot.status === 'planned');
  const noConflicts = body.summary.conflicts.length === 0;
  check(body, {
    'plan: every robot planned': () => allPlanned,
    'plan: no conflicts reported': () => noConflicts,
  });
  plansPlanned.add(allPlanned && noConflicts);
  serverPlanningMs.add(body.timings_ms.graph_build + body.timings_ms.search + body.timings_ms.coordination);
}

export default function (data) {
  planOnce(data.mapId);
}
