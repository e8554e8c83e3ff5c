// drcd's JSON API from the page: every call carries the bearer token kept in
// sessionStorage; a 401 asks for the token once (every call waiting at that
// moment shares the one form) and the call is retried with it.

const tokenKey = 'drc.token';

/** The bearer token of this browser tab, or null. */
export function storedToken() {
  return sessionStorage.getItem(tokenKey);
}

/** Authorization header for the stored token ({} without one). */
export function authHeaders() {
  const token = storedToken();
  return token ? { Authorization: `Bearer ${token}` } : {};
}

/** An HTTP failure: status, the problem+json (or null) and its detail. */
export class ApiError extends Error {
  constructor(status, problem, path) {
    const detail = problem && (problem.detail || problem.title);
    super(`${path}: HTTP ${status}${detail ? `: ${detail}` : ''}`);
    this.status = status;
    this.problem = problem;
    this.path = path;
  }
}

let pendingToken = null;  // the promise of the form on screen, shared by every 401

/**
 * Shows the token form and resolves once a token was submitted.
 * @param {string} reason why the token is asked for (shown in the form)
 */
export function askToken(reason) {
  if (pendingToken) return pendingToken;
  pendingToken = new Promise((resolve) => {
    const panel = document.getElementById('token-panel');
    const form = document.getElementById('token-form');
    const input = document.getElementById('token-input');
    document.getElementById('token-reason').textContent = reason;
    panel.hidden = false;
    input.value = '';
    input.focus();
    form.onsubmit = (event) => {
      event.preventDefault();
      const token = input.value.trim();
      if (!token) return;
      sessionStorage.setItem(tokenKey, token);
      panel.hidden = true;
      form.onsubmit = null;
      pendingToken = null;
      resolve(token);
    };
  });
  return pendingToken;
}

/** The reason shown in the token form after a 401 with the token sent. */
export function tokenReason(sentToken) {
  return sentToken
    ? 'drcd refused the token: type another one.'
    : 'drcd requires a bearer token (one of the lines of its --tokens file).';
}

async function problemOf(response) {
  try {
    return await response.json();
  } catch {
    return null;
  }
}

async function call(path, { method = 'GET', body, signal, accept = 'application/json' } = {}) {
  for (;;) {
    const sent = storedToken();
    const headers = { Accept: accept, ...authHeaders() };
    if (body !== undefined) headers['Content-Type'] = 'application/json';
    const response = await fetch(path, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
      signal,
      cache: 'no-store',
    });
    if (response.status === 401) {
      await response.text().catch(() => '');
      // A token typed while this call was under way: just retry with it.
      if (storedToken() === sent) await askToken(tokenReason(sent));
      continue;
    }
    if (!response.ok) throw new ApiError(response.status, await problemOf(response), path);
    return response;
  }
}

/**
 * Calls drcd: `api('/v1/controllers')`, `api(path, {method: 'POST', body})`.
 * Resolves with the parsed JSON (null for 204); rejects with ApiError.
 */
export async function api(path, options = {}) {
  const response = await call(path, options);
  return response.status === 204 ? null : response.json();
}

/** GET of a text document (e.g. /v1/openapi.yaml), with the token like api(). */
export async function apiText(path, accept = '*/*') {
  const response = await call(path, { accept });
  return response.text();
}
