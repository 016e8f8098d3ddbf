// The workbench page: wires the scenario store, the map and its editor, the planning panel
// (parameters read from /openapi.json), the results, playback and the λ2 chart.

import { ApiProblem, getJson, pointerTarget, postJson } from './api.js';
import { Lambda2Chart } from './chart.js';
import { el, robotColour } from './dom.js';
import { Editor } from './editor.js';
import { MapView } from './map.js';
import { ScenarioStore, emptyScenario, parseScenario, scenarioText } from './model.js';
import { describeParameters, enumValues, renderParameters } from './params.js';
import { Playback } from './playback.js';
import { ReservationsView, apiKey } from './reservations.js';
import { comparisonMaps, comparisonTables, drawOutlines, drawPaths, robotTable, summaryList } from './results.js';

const $ = (id) => document.getElementById(id);

const TOOL_HINTS = {
  select: 'Click to select, drag to move; drag the background to pan.',
  polygon: 'Click the vertices; close on the first vertex or with Enter; Escape cancels.',
  robot: 'Click the start, then the goal.',
};

const store = new ScenarioStore();
const map = new MapView($('map'));
const editor = new Editor(map, store, $('inspector'));
const playback = new Playback(map, { play: $('play'), speed: $('speed'), slider: $('time'), time: $('time-label') });
const chart = new Lambda2Chart($('lambda2'), (t) => playback.seek(t));
playback.onTime((t) => chart.moveCursor(t));
const reservations = new ReservationsView(map, $('reservations'), (message, kind) => {
  setStatus(message, kind);
  $('stop-watching').hidden = true;
});

/** The parameters of the plan request body, from the OpenAPI document. */
let parameterSpecs = [];
/** The plan on display (`result`) and each robot id's colour (`colours`). */
let shown = null;

function colours() {
  return new Map(store.scenario.robots.map((robot, index) => [robot.id, robotColour(index)]));
}

/** A parameter's value for the current scenario: its own, else the documented default. */
function parameter(name, fallback) {
  const spec = parameterSpecs.find((s) => s.name === name);
  return store.scenario.parameters[name] ?? spec?.default ?? fallback;
}

function setStatus(message, kind = 'info') {
  $('status').replaceChildren(message ? el('p', { class: kind }, message) : '');
}

function render() {
  map.drawGrid(store.scenario.workspace.bounds, editor.snap.step, editor.snap.enabled);
  editor.render();
}

function renderPlanningPanel() {
  $('algorithm').value = store.scenario.algorithm ?? 'mrpp';
  if (parameterSpecs.length > 0) {
    renderParameters($('parameters'), parameterSpecs, store.scenario.parameters, (name, value) => {
      store.edit(({ parameters }) => {
        if (value === undefined) delete parameters[name];
        else parameters[name] = value;
      });
    });
  }
}

function clearResult() {
  shown = null;
  map.element.classList.remove('has-result');
  editor.highlightRobot = null;
  map.draw('paths');
  map.draw('outlines');
  playback.clear();
  chart.clear();
  $('summary').replaceChildren();
  $('robots').replaceChildren();
}

/** The scenario changed: what was planned or reported for the old one no longer applies. */
function invalidate() {
  if (shown) clearResult();
  $('comparison').replaceChildren();
  setStatus('');
}

/** Counts the scenario's changes, so an answer for an older scenario is not shown as this one's. */
let revision = 0;

store.onChange((reason) => {
  revision += 1;
  invalidate();
  if (reason !== 'drag') editor.highlight = null;
  if (reason === 'load' || reason === 'history') {
    editor.selection = null;
    renderPlanningPanel();
  }
  if (reason === 'load') {
    map.fit(store.scenario.workspace.bounds);
    reservations.stop();
    $('stop-watching').hidden = true;
  }
  render();
});

let redrawPending = false;
map.onViewChange(() => {
  if (redrawPending) return;
  redrawPending = true;
  requestAnimationFrame(() => {
    redrawPending = false;
    editor.drawMap();
    if (shown) drawShownPaths();
    playback.draw();
  });
});

// Loading and saving.

function open(document, source) {
  try {
    store.replace(parseScenario(document));
    setStatus(`Opened ${source}.`);
  } catch (error) {
    setStatus(`${source} is not a scenario: ${error.message}`, 'error');
  }
}

async function openFile(file) {
  try {
    open(JSON.parse(await file.text()), file.name);
  } catch (error) {
    setStatus(`${file.name} is not JSON: ${error.message}`, 'error');
  }
}

for (const button of document.querySelectorAll('[data-example]')) {
  button.addEventListener('click', async () => {
    try {
      open(await getJson(button.dataset.example), button.textContent);
    } catch (error) {
      setStatus(`Could not load the example: ${error.message}`, 'error');
    }
  });
}
$('api-key').value = apiKey.get();
$('api-key').addEventListener('change', () => apiKey.set($('api-key').value));
$('map-form').addEventListener('submit', async (event) => {
  event.preventDefault();
  const id = $('map-id').value.trim();
  try {
    const registered = await getJson(`/v1/maps/${encodeURIComponent(id)}`);
    open({ ...store.scenario, workspace: registered.workspace }, `the workspace of map ${id} (the robots are kept)`);
  } catch (error) {
    setStatus(error instanceof ApiProblem ? error.summary() : `Cannot reach the server: ${error.message}`, 'error');
    return;
  }
  if (event.submitter?.value === 'watch') {
    reservations.start(id);
    $('stop-watching').hidden = false;
  }
});
$('stop-watching').addEventListener('click', () => {
  reservations.stop();
  $('stop-watching').hidden = true;
});
$('new-scenario').addEventListener('click', () => open(emptyScenario(), 'a new, empty workspace'));
$('file').addEventListener('change', (event) => {
  const [file] = event.target.files;
  if (file) openFile(file);
  event.target.value = '';
});
window.addEventListener('dragover', (event) => {
  event.preventDefault();
  document.body.classList.add('dropping');
});
window.addEventListener('dragleave', (event) => {
  if (!event.relatedTarget) document.body.classList.remove('dropping');
});
window.addEventListener('drop', (event) => {
  event.preventDefault();
  document.body.classList.remove('dropping');
  const [file] = event.dataTransfer.files;
  if (file) openFile(file);
});
$('save').addEventListener('click', () => {
  const link = el('a', {
    href: URL.createObjectURL(new Blob([scenarioText(store.scenario)], { type: 'application/json' })),
    download: 'scenario.json',
  });
  link.click();
  setTimeout(() => URL.revokeObjectURL(link.href), 0);
});
$('undo').addEventListener('click', () => store.undo());
$('redo').addEventListener('click', () => store.redo());

// Tools.

for (const button of document.querySelectorAll('[data-tool]')) {
  button.addEventListener('click', () => editor.setTool(button.dataset.tool));
}
editor.onToolChange((tool) => {
  for (const button of document.querySelectorAll('[data-tool]')) {
    button.setAttribute('aria-pressed', String(button.dataset.tool === tool));
  }
  $('snap').checked = editor.snap.enabled;
  $('tool-hint').textContent = TOOL_HINTS[tool];
  map.drawGrid(store.scenario.workspace.bounds, editor.snap.step, editor.snap.enabled);
});
$('snap').addEventListener('change', () => editor.toggleSnap($('snap').checked));
$('snap-step').addEventListener('change', () => {
  const step = Number($('snap-step').value);
  if (step > 0) editor.snap.step = step;
  else $('snap-step').value = editor.snap.step;
  render();
});
$('fit').addEventListener('click', () => map.fit(store.scenario.workspace.bounds));
window.addEventListener('keydown', (event) => {
  if (editor.handleKey(event)) {
    event.preventDefault();
  } else if (event.key === ' ' && event.target === document.body) {
    event.preventDefault();
    playback.toggle();
  }
});

// Planning.

function busy(on) {
  $('spinner').hidden = !on;
  $('plan').disabled = on;
  $('compare').disabled = on;
}

/**
 * Sends the scenario to `path`; returns the answer, or null after showing the problem (or when
 * the scenario changed meanwhile).
 */
async function request(path) {
  busy(true);
  setStatus('');
  editor.highlight = null;
  const sent = revision;
  try {
    const answer = await postJson(path, store.scenario);
    if (sent === revision) return answer;
    setStatus('The scenario changed while the server was planning; plan again.', 'error');
    return null;
  } catch (error) {
    if (sent !== revision) return null;
    if (error instanceof ApiProblem) {
      editor.highlight = pointerTarget(error.pointer);
      const where = editor.highlight ? ` (${editor.highlight.kind} ${editor.highlight.index + 1} is highlighted on the map)` : '';
      setStatus(`${error.summary()}${where}`, 'error');
    } else {
      setStatus(`Cannot reach the server: ${error.message}`, 'error');
    }
    return null;
  } finally {
    busy(false);
    editor.render();
  }
}

/** Shows one plan: paths, table, summary, playback and the λ2 chart. */
function show(result) {
  clearResult();
  shown = { result, colours: colours() };
  map.element.classList.add('has-result');
  drawOutlines(map, result);
  drawShownPaths();
  $('summary').replaceChildren(summaryList(result));
  renderRobotTable();
  playback.load(result, store.scenario.robots, shown.colours, parameter('communication_range', 5));
  chart.show(result, playback.end, parameter('lambda_min', 0.5));
}

function drawShownPaths() {
  drawPaths(map, shown.result, shown.colours, editor.highlightRobot, $('candidates').checked);
}

$('candidates').addEventListener('change', () => {
  map.element.classList.toggle('show-baselines', $('candidates').checked);
  if (shown) drawShownPaths();
});

function renderRobotTable() {
  $('robots').replaceChildren(
    robotTable(shown.result, shown.colours, editor.highlightRobot, (id) => {
      editor.highlightRobot = id;
      playback.choose(id);
      renderRobotTable();
      editor.drawMap();
      drawShownPaths();
    }),
  );
}

$('algorithm').addEventListener('change', () => {
  const algorithm = $('algorithm').value;
  store.edit((scenario) => (scenario.algorithm = algorithm));
});
$('plan').addEventListener('click', async () => {
  $('comparison').replaceChildren();
  const result = await request('/v1/plan?outlines=true');
  if (!result) return;
  show(result);
  setStatus(`Planned ${result.summary.planned} of ${result.robots.length} robots.`);
});
$('compare').addEventListener('click', async () => {
  const comparison = await request('/v1/compare');
  if (!comparison) return;
  const pick = (algorithm) => {
    show(comparison.results[algorithm]);
    setStatus(`Showing the ${algorithm.toUpperCase()} plan of the comparison.`);
  };
  const selector = el(
    'div',
    { class: 'toolbar' },
    'Show on the map:',
    ['mrpp', 'ca', 'oca'].map((algorithm) => el('button', { type: 'button', onclick: () => pick(algorithm) }, algorithm.toUpperCase())),
  );
  const drawings = comparisonMaps(store.scenario.workspace, comparison, colours(), pick);
  $('comparison').replaceChildren(comparisonTables(comparison, drawings, selector));
  pick(store.scenario.algorithm ?? 'mrpp');
});

async function loadParameters() {
  try {
    const document = await getJson('/openapi.json');
    parameterSpecs = describeParameters(document);
    $('algorithm').replaceChildren(...enumValues(document, 'Algorithm').map((a) => el('option', { value: a }, a.toUpperCase())));
  } catch (error) {
    $('algorithm').replaceChildren(...['mrpp', 'ca', 'oca'].map((a) => el('option', { value: a }, a.toUpperCase())));
    $('parameters').replaceChildren(el('p', { class: 'error' }, `Could not read /openapi.json: ${error.message}`));
  }
  renderPlanningPanel();
}

editor.setTool('select');
await loadParameters();
open(await getJson('/workbench/examples/paper.json').catch(() => emptyScenario()), 'the paper example');
