// A plan's paths on the map, its robot table, summary and timings, and the comparison tables of
// `/v1/compare`.

import { el, fmt, svg } from './dom.js';
import { polygonPath } from './map.js';

const CORNER_PX = 2.5;
const CANDIDATE_PX = 3;

/**
 * Each planned robot's path in its colour, with its corners; robot `chosen`'s stands out. With
 * `candidates`, also the CA/OCA candidate waypoints (small squares).
 */
export function drawPaths(map, result, colours, chosen, candidates) {
  const nodes = [];
  const half = map.px(CANDIDATE_PX);
  for (const plan of result.robots) {
    if (candidates) {
      for (const [x, y] of plan.candidate_waypoints) {
        nodes.push(svg('rect', { class: 'candidate', x: x - half, y: y - half, width: 2 * half, height: 2 * half, stroke: colours.get(plan.id) }));
      }
    }
    if (plan.waypoints.length < 2) continue;
    const colour = colours.get(plan.id);
    const d = `M${plan.waypoints.map((p) => `${p[0]} ${p[1]}`).join('L')}`;
    const corners = plan.waypoints.map((p) => svg('circle', { class: 'corner', cx: p[0], cy: p[1], r: map.px(CORNER_PX), fill: colour }));
    nodes.push(svg('g', { class: plan.id === chosen ? 'plan-path chosen' : 'plan-path', 'data-robot': plan.id }, svg('path', { d, stroke: colour }), ...corners));
  }
  map.draw('paths', ...nodes);
}

/**
 * Draws the inflated obstacles the plan's robots were planned in (the answer's
 * `configuration_spaces`, asked for with `?outlines=true`): one dashed outline per inflation,
 * titled with its distance and robots. A result without them (a comparison's) draws none.
 */
export function drawOutlines(map, result) {
  const nodes = (result.configuration_spaces ?? []).map((space) => {
    const d = space.rings.map((ring) => `M${ring.map((p) => `${p[0]} ${p[1]}`).join('L')}Z`).join('');
    return svg(
      'path',
      { class: 'cspace-outline', d, 'data-inflation': space.inflation, 'data-robots': space.robots.join(' ') },
      svg('title', {}, `obstacles inflated by ${fmt(space.inflation, 3)} m: the configuration space of ${space.robots.join(', ')}`),
    );
  });
  map.draw('outlines', ...nodes);
}

function table(headers, rows) {
  return el('table', {}, el('thead', {}, el('tr', {}, headers.map((h) => el('th', {}, h)))), el('tbody', {}, rows));
}

/**
 * The robot table; clicking a row calls `choose(id)` (again: `choose(null)`). `chosen` is the
 * highlighted robot's id.
 */
export function robotTable(result, colours, chosen, choose) {
  const rows = result.robots.map((plan) =>
    el(
      'tr',
      {
        class: [plan.status !== 'planned' && 'not-planned', plan.id === chosen && 'chosen'].filter(Boolean).join(' ') || undefined,
        title: plan.reason,
        onclick: () => choose(plan.id === chosen ? null : plan.id),
      },
      el('td', {}, el('span', { class: 'swatch', style: `background: ${colours.get(plan.id)}` }), plan.id),
      el('td', {}, plan.status),
      el('td', { class: 'number' }, fmt(plan.length)),
      el('td', { class: 'number' }, fmt(plan.arrival_time)),
      el('td', { class: 'number' }, fmt(plan.wait_time)),
      el('td', { class: 'number' }, fmt(plan.min_clearance, 3)),
      el('td', {}, plan.solver ?? '–'),
      el('td', {}, plan.fallback ? 'yes' : 'no'),
    ),
  );
  return table(['robot', 'status', 'length (m)', 'arrival (s)', 'wait (s)', 'min clearance (m)', 'solver', 'fallback'], rows);
}

/** The fleet totals and the server's timings. */
export function summaryList(result) {
  const s = result.summary;
  const timings = result.timings_ms;
  const items = [
    ['algorithm / coordination', `${result.algorithm} / ${result.coordination}`],
    ['planned / unreachable / failed', `${s.planned} / ${s.unreachable} / ${s.failed}`],
    ['total length', `${fmt(s.total_length)} m`],
    ['makespan', `${fmt(s.makespan)} s`],
    ['sum of arrival times', `${fmt(s.sum_of_arrival_times)} s`],
    ['min separation', `${fmt(s.min_separation, 3)} m`],
    ['conflicts', `${s.conflicts.length}`],
    ['min λ2', fmt(result.min_lambda2, 3)],
    ['timings (ms)', `graph ${fmt(timings.graph_build, 1)}, search ${fmt(timings.search, 1)}, coordination ${fmt(timings.coordination, 1)}`],
    ['cache', result.cache ?? '–'],
  ];
  return el('dl', { class: 'summary' }, items.flatMap(([name, value]) => [el('dt', {}, name), el('dd', {}, value)]));
}

const ALGORITHMS = ['mrpp', 'ca', 'oca'];

function perAlgorithm(name, values, digits) {
  return el('tr', {}, el('th', {}, name), ALGORITHMS.map((a) => el('td', { class: 'number' }, typeof values[a] === 'number' ? fmt(values[a], digits) : String(values[a] ?? '–'))));
}

/**
 * The comparison's fleet table, percentage differences, per-robot table and timings, under its
 * heading and the nodes `above` (the drawings).
 */
export function comparisonTables(comparison, ...above) {
  const c = comparison;
  const fleet = table(
    ['', 'MRPP', 'CA', 'OCA'],
    [
      perAlgorithm('total length (m)', c.total_length),
      perAlgorithm('average length (m)', c.average_length),
      perAlgorithm('makespan (s)', c.makespan),
      perAlgorithm('min separation (m)', c.min_separation, 3),
      perAlgorithm('conflicts', c.conflicts, 0),
      perAlgorithm('min λ2', c.min_lambda2, 3),
      perAlgorithm('planned', c.planned, 0),
      perAlgorithm('unreachable', c.unreachable, 0),
      perAlgorithm('failed', c.failed, 0),
      perAlgorithm('computation (ms)', { mrpp: c.timings_ms.mrpp.total, ca: c.timings_ms.ca.total, oca: c.timings_ms.oca.total }, 1),
    ],
  );
  const d = c.differences_percent;
  const differences = el(
    'p',
    {},
    `Average path length differences (L_A − L_B) / L_A: MRPP vs CA ${fmt(d.mrpp_vs_ca)} %, MRPP vs OCA ${fmt(d.mrpp_vs_oca)} %, CA vs OCA ${fmt(d.ca_vs_oca)} %. `,
    'MRPP searches the full visibility graph, so its paths are the shortest; CA and OCA trade length for smaller graphs and (OCA) clearance.',
  );
  const robots = table(
    ['robot', 'length MRPP', 'CA', 'OCA', 'MRPP vs CA %', 'MRPP vs OCA %', 'CA vs OCA %', 'arrival MRPP', 'CA', 'OCA', 'clearance MRPP', 'CA', 'OCA', 'graph MRPP (V/E)', 'CA', 'OCA'],
    c.robots.map((r) =>
      el(
        'tr',
        {},
        el('td', {}, r.id),
        ALGORITHMS.map((a) => el('td', { class: 'number' }, fmt(r.length[a]))),
        ['mrpp_vs_ca', 'mrpp_vs_oca', 'ca_vs_oca'].map((k) => el('td', { class: 'number' }, fmt(r.differences_percent[k]))),
        ALGORITHMS.map((a) => el('td', { class: 'number' }, fmt(r.arrival_time[a]))),
        ALGORITHMS.map((a) => el('td', { class: 'number' }, fmt(r.min_clearance[a], 3))),
        ALGORITHMS.map((a) => el('td', { class: 'number' }, `${r.graph[a].vertices}/${r.graph[a].edges}`)),
      ),
    ),
  );
  return el(
    'div',
    { class: 'comparison' },
    el('h3', {}, `Comparison (coordination ${c.coordination}; shared build ${fmt(c.shared_build_ms, 1)} ms)`),
    above,
    fleet,
    differences,
    el('h4', {}, 'Per robot'),
    el('div', { class: 'scroll' }, robots),
  );
}

/**
 * The three plans of a comparison side by side, each a small drawing of the workspace (y up)
 * with that algorithm's paths; clicking one calls `pick(algorithm)`.
 */
export function comparisonMaps(workspace, comparison, colours, pick) {
  const { min, max } = workspace.bounds;
  const width = max[0] - min[0];
  const height = max[1] - min[1];
  const figures = ALGORITHMS.map((algorithm) => {
    const result = comparison.results[algorithm];
    const paths = result.robots
      .filter((plan) => plan.waypoints.length >= 2)
      .map((plan) => svg('path', { class: 'path', d: `M${plan.waypoints.map((p) => `${p[0]} ${p[1]}`).join('L')}`, stroke: colours.get(plan.id) }));
    const drawing = svg(
      'svg',
      { viewBox: `${min[0]} ${-max[1]} ${width} ${height}`, role: 'img', 'aria-label': `${algorithm} paths` },
      svg(
        'g',
        { transform: 'scale(1 -1)' },
        svg('rect', { class: 'bounds', x: min[0], y: min[1], width, height }),
        workspace.obstacles.map((obstacle) => svg('path', { class: 'obstacle', d: polygonPath(obstacle.vertices) })),
        paths,
      ),
    );
    const caption = `${algorithm.toUpperCase()}: ${fmt(comparison.total_length[algorithm])} m in total, makespan ${fmt(comparison.makespan[algorithm])} s`;
    return el('figure', { onclick: () => pick(algorithm), title: 'Show this plan on the map' }, drawing, el('figcaption', {}, caption));
  });
  return el('div', { class: 'compare-maps' }, figures);
}
