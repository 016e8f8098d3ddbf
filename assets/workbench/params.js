// The planning parameters, described by the service's own OpenAPI document (the `Parameters`
// schema): every field with its description, default and range, so new parameters appear here
// without a change to the page.

import { el } from './dom.js';

/** Parameters shown before the others. */
const FIRST = ['coordination'];

function resolve(document, schema) {
  const ref = schema.$ref ?? schema.oneOf?.find((option) => option.$ref)?.$ref;
  if (!ref) return schema;
  return document.components.schemas[ref.split('/').pop()];
}

/** The fields of `Parameters` in `document`, each `{ name, type, options, nullable, ... }`. */
export function describeParameters(document) {
  const properties = document.components.schemas.Parameters.properties;
  const names = Object.keys(properties).sort((a, b) => rank(a) - rank(b) || a.localeCompare(b));
  return names.map((name) => {
    const schema = properties[name];
    const target = resolve(document, schema);
    const description = schema.description ?? schema.oneOf?.find((o) => o.description)?.description ?? target.description ?? '';
    return {
      name,
      type: target.enum ? 'enum' : target.type,
      options: target.enum ?? [],
      nullable: Boolean(schema.oneOf?.some((option) => option.type === 'null')),
      default: schema.default ?? null,
      minimum: schema.minimum ?? schema.exclusiveMinimum,
      exclusiveMinimum: schema.exclusiveMinimum !== undefined,
      maximum: schema.maximum,
      description: description.replace(/\s+/g, ' '),
    };
  });
}

function rank(name) {
  const index = FIRST.indexOf(name);
  return index === -1 ? FIRST.length : index;
}

/** The allowed values of the component schema `name` (an enum), e.g. `Algorithm`. */
export function enumValues(document, name) {
  return document.components.schemas[name]?.enum ?? [];
}

function range(spec) {
  if (spec.minimum === undefined && spec.maximum === undefined) return '';
  const low = spec.minimum === undefined ? '' : `${spec.exclusiveMinimum ? '>' : '≥'} ${spec.minimum}`;
  const high = spec.maximum === undefined ? '' : `≤ ${spec.maximum}`;
  return [low, high].filter(Boolean).join(', ');
}

/**
 * One input per parameter in `container`, showing `parameters` (the scenario's) over the
 * defaults; `update(name, value)` gets each change (`undefined`: back to the default).
 */
export function renderParameters(container, specs, parameters, update) {
  container.replaceChildren(
    ...specs.map((spec) => {
      const current = parameters[spec.name] ?? spec.default;
      const input = spec.type === 'enum' ? enumInput(spec, current) : numberInput(spec, current);
      input.id = `parameter-${spec.name}`;
      input.addEventListener('change', () => {
        const value = readValue(spec, input.value);
        if (value === null) {
          input.setCustomValidity(`expected a number ${range(spec)}`);
          input.reportValidity();
          return;
        }
        input.setCustomValidity('');
        update(spec.name, value === spec.default || value === '' ? undefined : value);
      });
      const facts = [`default ${spec.default ?? 'none'}`, range(spec)].filter(Boolean).join('; ');
      return el(
        'div',
        { class: 'parameter', title: spec.description },
        el('label', { for: input.id }, spec.name),
        input,
        el('small', {}, `${spec.description} (${facts})`),
      );
    }),
  );
}

function enumInput(spec, current) {
  const options = spec.nullable ? ['', ...spec.options] : spec.options;
  return el(
    'select',
    {},
    options.map((option) =>
      el('option', { value: option, selected: option === (current ?? '') }, option === '' ? '(algorithm default)' : option),
    ),
  );
}

function numberInput(spec, current) {
  return el('input', {
    type: 'number',
    value: current ?? '',
    min: spec.exclusiveMinimum ? undefined : spec.minimum,
    max: spec.maximum,
    step: spec.type === 'integer' ? 1 : 'any',
  });
}

/** The typed value of an input, or null when a number is not one. */
function readValue(spec, text) {
  if (spec.type === 'enum') return text;
  if (text.trim() === '') return spec.default;
  const value = Number(text);
  if (!Number.isFinite(value) || (spec.type === 'integer' && !Number.isInteger(value))) return null;
  return value;
}
