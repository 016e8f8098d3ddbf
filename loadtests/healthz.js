// The ceiling: `GET /healthz`, the cheapest answer the server gives, for comparing the other
// scripts' request rates with what the HTTP stack alone reaches on this machine.
//
//   VUS=64 loadtests/run.sh loadtests/healthz.js

import http from 'k6/http';
import { check } from 'k6';
import { BASE_URL } from './lib/common.js';

export const options = {
  vus: Number(__ENV.VUS || 8),
  duration: __ENV.DURATION || '10s',
  thresholds: { http_req_failed: ['rate<0.01'], checks: ['rate>0.99'] },
};

export default function () {
  check(http.get(`${BASE_URL}/healthz`), { 'healthz: 200': (r) => r.status === 200 });
}
