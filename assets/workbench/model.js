// The scenario being edited, in exactly the CLI's document format (src/scenario.rs), with an
// undo/redo stack of snapshots.

const UNDO_LIMIT = 200;

/** An empty 10 m × 10 m workspace without robots. */
export function emptyScenario() {
  return {
    workspace: { bounds: { min: [0, 0], max: [10, 10] }, obstacles: [] },
    robots: [],
    algorithm: 'mrpp',
    parameters: {},
  };
}

function isPoint(value) {
  return Array.isArray(value) && value.length === 2 && value.every(Number.isFinite);
}

/**
 * Checks the shape of a scenario document (the server checks the rest) and returns it with the
 * optional members filled in; throws an Error naming the first offending field.
 */
export function parseScenario(document) {
  const fail = (field, expected) => {
    throw new Error(`${field}: expected ${expected}`);
  };
  if (!document || typeof document !== 'object') fail('scenario', 'a JSON object');
  const { workspace, robots } = document;
  if (!workspace || typeof workspace !== 'object') fail('workspace', 'an object');
  const bounds = workspace.bounds;
  if (!bounds || !isPoint(bounds.min) || !isPoint(bounds.max)) fail('workspace.bounds', '{"min": [x, y], "max": [x, y]}');
  const obstacles = workspace.obstacles ?? [];
  if (!Array.isArray(obstacles)) fail('workspace.obstacles', 'an array');
  obstacles.forEach((obstacle, i) => {
    if (!obstacle || !Array.isArray(obstacle.vertices) || !obstacle.vertices.every(isPoint)) {
      fail(`workspace.obstacles[${i}].vertices`, 'an array of [x, y]');
    }
  });
  if (!Array.isArray(robots)) fail('robots', 'an array');
  robots.forEach((robot, i) => {
    if (!robot || !isPoint(robot.start)) fail(`robots[${i}].start`, '[x, y]');
    if (!isPoint(robot.goal)) fail(`robots[${i}].goal`, '[x, y]');
  });
  return {
    ...document,
    workspace: { ...workspace, obstacles },
    algorithm: document.algorithm ?? 'mrpp',
    parameters: document.parameters ?? {},
  };
}

/** The scenario as the file `fleetplan plan` reads. */
export function scenarioText(scenario) {
  return `${JSON.stringify(scenario, null, 2)}\n`;
}

/** An id of the form `prefix` + number that `taken` does not contain. */
export function freshId(prefix, taken) {
  const used = new Set(taken);
  for (let n = used.size + 1; ; n += 1) {
    if (!used.has(`${prefix}${n}`)) return `${prefix}${n}`;
  }
}

/** The current scenario and its history. Listeners run after every change. */
export class ScenarioStore {
  constructor(scenario = emptyScenario()) {
    this.scenario = scenario;
    this.past = [];
    this.future = [];
    this.listeners = [];
  }

  onChange(listener) {
    this.listeners.push(listener);
  }

  notify(reason) {
    for (const listener of this.listeners) listener(reason);
  }

  /** Remembers the current state so the next change can be undone. */
  checkpoint() {
    this.past.push(structuredClone(this.scenario));
    if (this.past.length > UNDO_LIMIT) this.past.shift();
    this.future = [];
  }

  /** Applies `mutate` to the scenario as one undoable step. */
  edit(mutate) {
    this.checkpoint();
    mutate(this.scenario);
    this.notify('edit');
  }

  /** A change in progress (a drag) after its checkpoint: not a step of its own. */
  touch() {
    this.notify('drag');
  }

  /** Replaces the whole scenario (loading a file); undoable too. */
  replace(scenario) {
    this.checkpoint();
    this.scenario = scenario;
    this.notify('load');
  }

  undo() {
    this.step(this.past, this.future);
  }

  redo() {
    this.step(this.future, this.past);
  }

  step(from, to) {
    if (from.length === 0) return;
    to.push(this.scenario);
    this.scenario = from.pop();
    this.notify('history');
  }
}
