// Editing the scenario on the map: polygons, robots, dragging, deleting, the inspector fields,
// keyboard shortcuts and grid snapping. Every change goes through the ScenarioStore (undoable).

import { el, svg, robotColour } from './dom.js';
import { label, placeLabels, polygonPath } from './map.js';
import { freshId } from './model.js';

const HANDLE_PX = 5;
const DEFAULT_RADIUS = 0.2;

export class Editor {
  constructor(map, store, inspector) {
    this.map = map;
    this.store = store;
    this.inspector = inspector;
    this.tool = 'select'; // 'select' | 'polygon' | 'robot'
    this.selection = null; // { kind: 'obstacle' | 'robot', index }
    this.draft = []; // polygon vertices or a robot's start, while placing
    this.cursor = null;
    this.snap = { enabled: false, step: 0.5 };
    this.highlight = null; // { kind, index } blamed by the server
    this.highlightRobot = null; // id chosen in the results table
    this.toolListeners = [];
    map.backgroundClick = (point) => this.click(this.snapped(point));
    map.hover = (point) => {
      this.cursor = this.snapped(point);
      if (this.tool !== 'select' && this.draft.length > 0) this.renderDraft();
    };
  }

  onToolChange(listener) {
    this.toolListeners.push(listener);
  }

  setTool(tool) {
    this.tool = tool;
    this.draft = [];
    this.map.element.dataset.tool = tool;
    for (const listener of this.toolListeners) listener(tool);
    this.renderDraft();
  }

  snapped(point) {
    if (!this.snap.enabled || !(this.snap.step > 0)) return point;
    const step = this.snap.step;
    return point.map((c) => Number((Math.round(c / step) * step).toFixed(9)));
  }

  select(selection) {
    this.selection = selection;
    this.render();
  }

  /** A click on the background: a vertex, a robot's start or goal, or clearing the selection. */
  click(point) {
    if (this.tool === 'polygon') {
      this.draft.push(point);
      this.renderDraft();
    } else if (this.tool === 'robot') {
      if (this.draft.length === 0) {
        this.draft = [point];
        this.renderDraft();
      } else {
        this.addRobot(this.draft[0], point);
      }
    } else if (this.selection) {
      this.select(null);
    }
  }

  closePolygon() {
    if (this.draft.length < 3) return;
    const vertices = this.draft;
    this.draft = [];
    const obstacles = this.store.scenario.workspace.obstacles;
    const id = freshId('O', obstacles.map((o) => o.id));
    this.store.edit((scenario) => scenario.workspace.obstacles.push({ id, vertices }));
    this.select({ kind: 'obstacle', index: obstacles.length - 1 });
  }

  addRobot(start, goal) {
    this.draft = [];
    const robots = this.store.scenario.robots;
    const last = robots[robots.length - 1];
    const robot = {
      id: freshId('R', robots.map((r) => r.id)),
      start,
      goal,
      radius: last ? last.radius : DEFAULT_RADIUS,
      speed: last ? last.speed : 1,
    };
    this.store.edit((scenario) => scenario.robots.push(robot));
    this.select({ kind: 'robot', index: robots.length - 1 });
  }

  deleteSelection() {
    const selection = this.selection;
    if (!selection) return;
    this.selection = null;
    this.store.edit((scenario) => {
      const list = selection.kind === 'obstacle' ? scenario.workspace.obstacles : scenario.robots;
      list.splice(selection.index, 1);
    });
  }

  /** The keyboard shortcuts; returns whether `event` was one. */
  handleKey(event) {
    const typing = event.target.closest?.('input, select, textarea');
    const key = event.key;
    const mod = event.ctrlKey || event.metaKey;
    if (mod && key.toLowerCase() === 'z' && !typing) {
      if (event.shiftKey) this.store.redo();
      else this.store.undo();
      return true;
    }
    if (typing) return false;
    if (key === 'Enter' && this.tool === 'polygon') this.closePolygon();
    else if (key === 'Escape' && this.draft.length > 0) this.setTool(this.tool);
    else if (key === 'Escape') this.select(null);
    else if ((key === 'Delete' || key === 'Backspace') && this.selection) this.deleteSelection();
    else if (!mod && key === 'v') this.setTool('select');
    else if (!mod && key === 'p') this.setTool('polygon');
    else if (!mod && key === 'r') this.setTool('robot');
    else if (!mod && key === 'g') this.toggleSnap();
    else return false;
    return true;
  }

  toggleSnap(enabled = !this.snap.enabled) {
    this.snap.enabled = enabled;
    for (const listener of this.toolListeners) listener(this.tool);
    this.render();
  }

  /**
   * Drags from a press on a shape: `place(offset)` gets the snapped displacement from the press
   * point. The first movement makes the undo checkpoint, so a plain click changes nothing.
   */
  drag(event, place) {
    event.preventDefault();
    event.stopPropagation();
    const origin = this.map.toWorld(event);
    let moved = false;
    const move = (moving) => {
      const at = this.map.toWorld(moving);
      if (!moved) {
        moved = true;
        this.store.checkpoint();
      }
      place([at[0] - origin[0], at[1] - origin[1]]);
      this.store.touch();
    };
    const up = () => {
      window.removeEventListener('pointermove', move);
      window.removeEventListener('pointerup', up);
      if (moved) this.store.notify('edit');
    };
    window.addEventListener('pointermove', move);
    window.addEventListener('pointerup', up);
  }

  /** Moves the point `target[key]` with the drag, snapped. */
  dragPoint(event, target, key) {
    const from = [...target[key]];
    this.drag(event, (offset) => {
      target[key] = this.snapped([from[0] + offset[0], from[1] + offset[1]]);
    });
  }

  /** Moves a whole obstacle; its first vertex lands on the grid when snapping. */
  dragObstacle(event, obstacle) {
    const from = obstacle.vertices.map((v) => [...v]);
    this.drag(event, (offset) => {
      const anchor = this.snapped([from[0][0] + offset[0], from[0][1] + offset[1]]);
      const dx = anchor[0] - from[0][0];
      const dy = anchor[1] - from[0][1];
      obstacle.vertices = from.map((v) => [v[0] + dx, v[1] + dy]);
    });
  }

  handle(at, attributes) {
    return svg('circle', { cx: at[0], cy: at[1], r: this.map.px(HANDLE_PX), ...attributes });
  }

  isBlamed(kind, index) {
    return this.highlight?.kind === kind && this.highlight.index === index;
  }

  /** Draws the scenario and refreshes the inspector. */
  render() {
    this.drawMap();
    this.renderInspector();
  }

  /** Draws the bounds, obstacles, robots and the shape being placed. */
  drawMap() {
    const { workspace, robots } = this.store.scenario;
    const { min, max } = workspace.bounds;
    const frame = { x: min[0], y: min[1], width: max[0] - min[0], height: max[1] - min[1] };
    // The white floor lies under the grid and the paths; the outline is drawn with the obstacles.
    this.map.draw('floor', svg('rect', { class: 'floor', ...frame }));
    const nodes = [svg('rect', { class: 'bounds', ...frame })];
    workspace.obstacles.forEach((obstacle, index) => {
      const selected = this.selection?.kind === 'obstacle' && this.selection.index === index;
      const classes = ['obstacle', selected && 'selected', this.isBlamed('obstacle', index) && 'blamed'];
      nodes.push(
        svg('path', {
          class: classes.filter(Boolean).join(' '),
          d: polygonPath(obstacle.vertices),
          onpointerdown: (event) => {
            if (this.tool !== 'select' || event.button !== 0) return;
            this.select({ kind: 'obstacle', index });
            this.dragObstacle(event, this.store.scenario.workspace.obstacles[index]);
          },
        }),
      );
      if (selected) {
        obstacle.vertices.forEach((vertex, v) => {
          nodes.push(
            this.handle(vertex, {
              class: 'handle',
              onpointerdown: (event) => this.dragPoint(event, this.store.scenario.workspace.obstacles[index].vertices, v),
            }),
          );
        });
      }
    });
    const marks = robots.flatMap((robot) => [robot.start, robot.goal].map((at) => {
      const r = this.markRadius(robot);
      return [at[0] - r, at[1] - r, at[0] + r, at[1] + r];
    }));
    const labels = placeLabels(
      this.map,
      robots.map((robot) => ({ at: robot.start, clearance: this.markRadius(robot), text: robot.id })),
      marks,
    );
    robots.forEach((robot, index) => nodes.push(this.robotShape(robot, index, labels[index])));
    this.map.draw('scenario', ...nodes);
    this.renderDraft();
  }

  /** Radius of a robot's start and goal marks, metres: its true radius, at least 3 px. */
  markRadius(robot) {
    return Math.max(Number(robot.radius) || 0, this.map.px(3));
  }

  robotShape(robot, index, labelAt) {
    const selected = this.selection?.kind === 'robot' && this.selection.index === index;
    const chosen = this.highlightRobot === robot.id;
    const colour = robotColour(index);
    const classes = ['robot', selected && 'selected', chosen && 'chosen', this.isBlamed('robot', index) && 'blamed'];
    const grab = (key) => (event) => {
      if (event.button !== 0 || this.tool !== 'select') return;
      this.select({ kind: 'robot', index });
      this.dragPoint(event, this.store.scenario.robots[index], key);
    };
    const radius = this.markRadius(robot);
    const cross = this.map.px(6);
    const [gx, gy] = robot.goal;
    return svg(
      'g',
      { class: classes.filter(Boolean).join(' '), style: `--robot: ${colour}` },
      svg('path', { class: 'route', d: `M${robot.start[0]} ${robot.start[1]}L${gx} ${gy}` }),
      svg('circle', { class: 'start', cx: robot.start[0], cy: robot.start[1], r: radius, onpointerdown: grab('start') }),
      svg('path', {
        class: 'goal-cross',
        d: `M${gx - cross} ${gy - cross}L${gx + cross} ${gy + cross}M${gx - cross} ${gy + cross}L${gx + cross} ${gy - cross}`,
      }),
      svg('circle', { class: 'goal', cx: gx, cy: gy, r: radius, onpointerdown: grab('goal') }),
      label(this.map, labelAt, robot.id, 11, { class: 'robot-label', 'data-robot': robot.id }),
    );
  }

  /** The polygon or robot being placed, to the cursor. */
  renderDraft() {
    if (this.draft.length === 0) {
      this.map.draw('draft');
      return;
    }
    const points = this.cursor ? [...this.draft, this.cursor] : this.draft;
    const d = `M${points.map((p) => `${p[0]} ${p[1]}`).join('L')}`;
    const nodes = [svg('path', { class: 'draft-line', d })];
    this.draft.forEach((point, i) => {
      const closing = this.tool === 'polygon' && i === 0 && this.draft.length >= 3;
      nodes.push(
        this.handle(point, {
          class: closing ? 'handle closing' : 'handle',
          onpointerdown: closing
            ? (event) => {
                event.preventDefault();
                event.stopPropagation();
                this.closePolygon();
              }
            : undefined,
        }),
      );
    });
    this.map.draw('draft', ...nodes);
  }

  /** The side panel's fields for the selection, or the workspace bounds when nothing is selected. */
  renderInspector() {
    const scenario = this.store.scenario;
    const selection = this.selection;
    if (selection?.kind === 'robot' && scenario.robots[selection.index]) {
      const robot = scenario.robots[selection.index];
      this.inspector.replaceChildren(
        el('h3', {}, `Robot ${robot.id}`),
        this.field('id', robot.id, 'text', (value) => (scenario.robots[selection.index].id = value)),
        this.numberField('radius (m)', robot.radius ?? 0, { min: 0, step: 0.05 }, (v) => (scenario.robots[selection.index].radius = v)),
        this.numberField('speed (m/s)', robot.speed ?? 1, { min: 0.001, step: 0.1 }, (v) => (scenario.robots[selection.index].speed = v)),
        this.numberField('departure (s)', robot.departure ?? 0, { min: 0, step: 0.5 }, (v) => {
          if (v === 0) delete scenario.robots[selection.index].departure;
          else scenario.robots[selection.index].departure = v;
        }),
        el('p', { class: 'hint' }, 'Drag the disc (start) or the cross (goal). Del removes the robot.'),
      );
    } else if (selection?.kind === 'obstacle' && scenario.workspace.obstacles[selection.index]) {
      const obstacle = scenario.workspace.obstacles[selection.index];
      this.inspector.replaceChildren(
        el('h3', {}, `Obstacle ${obstacle.id}`),
        this.field('id', obstacle.id, 'text', (value) => (scenario.workspace.obstacles[selection.index].id = value)),
        el('p', { class: 'hint' }, `${obstacle.vertices.length} vertices. Drag a handle to move a vertex, the body to move it all. Del removes it.`),
      );
    } else {
      const bounds = scenario.workspace.bounds;
      const corner = (key, axis, name) =>
        this.numberField(name, bounds[key][axis], { step: 0.5 }, (v) => (scenario.workspace.bounds[key][axis] = v));
      this.inspector.replaceChildren(
        el('h3', {}, 'Workspace bounds'),
        el('div', { class: 'pair' }, corner('min', 0, 'min x'), corner('min', 1, 'min y')),
        el('div', { class: 'pair' }, corner('max', 0, 'max x'), corner('max', 1, 'max y')),
        el('p', { class: 'hint' }, `${scenario.workspace.obstacles.length} obstacles, ${scenario.robots.length} robots. Click one to edit it.`),
      );
    }
  }

  field(name, value, type, apply, attributes = {}) {
    const input = el('input', {
      type,
      value,
      ...attributes,
      onchange: () => {
        const parsed = type === 'number' ? Number(input.value) : input.value;
        if (type === 'number' && (input.value.trim() === '' || !Number.isFinite(parsed))) {
          input.value = value;
          return;
        }
        this.store.edit(() => apply(parsed));
      },
    });
    return el('label', { class: 'field' }, el('span', {}, name), input);
  }

  numberField(name, value, attributes, apply) {
    return this.field(name, value, 'number', apply, { ...attributes, step: attributes.step ?? 'any' });
  }
}
