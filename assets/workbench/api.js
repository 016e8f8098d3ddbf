// The service's public API: JSON requests and RFC 9457 problem documents.

/** A refused request: the problem document's fields, plus Retry-After when the server sent one. */
export class ApiProblem extends Error {
  constructor(status, problem, retryAfter) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.title = problem.title || `HTTP ${status}`;
    this.detail = problem.detail || '';
    this.pointer = problem.pointer || null;
    this.retryAfter = retryAfter;
  }

  /** One line for the user: what kind of refusal, and what to do about it. */
  summary() {
    if (this.status === 503) {
      return this.retryAfter !== null
        ? `Server busy, retry in ${this.retryAfter} s (${this.title}).`
        : `Server unavailable: ${this.title}.`;
    }
    if (this.status === 504) return `Deadline exceeded: ${this.detail}`;
    return `${this.title}: ${this.detail}`;
  }
}

/** POSTs `body` as JSON to `path`; resolves to the JSON answer or rejects with an ApiProblem. */
export async function postJson(path, body) {
  const response = await fetch(path, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json', Accept: 'application/json' },
    body: JSON.stringify(body),
  });
  return answer(response);
}

/** GETs the JSON document at `path`, with extra request `headers`. */
export async function getJson(path, headers = {}) {
  return answer(await fetch(path, { headers: { Accept: 'application/json', ...headers } }));
}

async function answer(response) {
  const text = await response.text();
  let document = null;
  try {
    document = text ? JSON.parse(text) : null;
  } catch {
    document = null;
  }
  if (response.ok && document !== null) return document;
  const retry = Number.parseInt(response.headers.get('Retry-After') ?? '', 10);
  const problem = document && typeof document === 'object' ? document : { title: response.statusText, detail: text };
  throw new ApiProblem(response.status, problem, Number.isFinite(retry) ? retry : null);
}

/**
 * What a problem's JSON pointer blames on the map: `{ kind: 'obstacle' | 'robot', index }`, or
 * null when it names neither (`/workspace/obstacles/3/vertices/1` is obstacle 3).
 */
export function pointerTarget(pointer) {
  const match = /^\/(?:workspace\/(obstacles)|(robots))\/(\d+)(?:\/|$)/.exec(pointer || '');
  if (!match) return null;
  return { kind: match[1] ? 'obstacle' : 'robot', index: Number(match[3]) };
}
