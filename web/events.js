// A controller's server-sent events (GET /v1/controllers/{id}/events) read
// with fetch() and a stream reader: EventSource cannot send the bearer token.
// The stream reconnects with exponential backoff (1 s doubling to 30 s, or
// drcd's Retry-After) until closed, the controller is deleted or gone.

import { askToken, authHeaders, storedToken, tokenReason } from './api.js';

/**
 * Splits an SSE byte stream into events. Feed it decoded text in any
 * chunking; it calls onEvent({event, data, id}) at every blank line.
 */
export class SseParser {
  constructor(onEvent) {
    this.onEvent = onEvent;
    this.buffer = '';
    this.reset();
  }

  reset() {
    this.event = '';
    this.data = [];
    this.id = null;
  }

  /** Consumes the text, dispatching every complete event. */
  push(text) {
    this.buffer += text;
    let newline;
    while ((newline = this.buffer.search(/\r\n|\r|\n/)) >= 0) {
      const line = this.buffer.slice(0, newline);
      const width = this.buffer.startsWith('\r\n', newline) ? 2 : 1;
      // A lone \r at the end of a chunk may be the first half of \r\n.
      if (width === 1 && this.buffer[newline] === '\r' && newline + 1 === this.buffer.length) break;
      this.buffer = this.buffer.slice(newline + width);
      this.line(line);
    }
  }

  /** The stream ended: a last lone \r ends its line (an unfinished event is dropped, as in EventSource). */
  end() {
    if (this.buffer.endsWith('\r')) {
      this.buffer = this.buffer.slice(0, -1);
      this.line(this.buffer);
    }
    this.buffer = '';
    this.reset();
  }

  line(line) {
    if (line === '') {
      if (this.data.length > 0) {
        this.onEvent({ event: this.event || 'message', data: this.data.join('\n'), id: this.id });
      }
      this.reset();
      return;
    }
    if (line.startsWith(':')) return;  // a comment: keepalive
    const colon = line.indexOf(':');
    const field = colon < 0 ? line : line.slice(0, colon);
    let value = colon < 0 ? '' : line.slice(colon + 1);
    if (value.startsWith(' ')) value = value.slice(1);
    if (field === 'event') this.event = value;
    else if (field === 'data') this.data.push(value);
    else if (field === 'id') this.id = value;
  }
}

const sleep = (ms, signal) =>
  new Promise((resolve) => {
    const timer = setTimeout(resolve, ms);
    signal.addEventListener('abort', () => { clearTimeout(timer); resolve(); }, { once: true });
  });

/**
 * Follows a controller's events until close() is called.
 * handlers: {controller, step, reset, deleted, dropped}(data) for the events,
 * status(text, state) for the connection ('open', 'retrying', 'closed', 'gone').
 * Returns {close()}.
 */
export function followEvents(controllerId, handlers) {
  const abort = new AbortController();
  const { signal } = abort;
  const path = `/v1/controllers/${encodeURIComponent(controllerId)}/events`;
  const status = handlers.status || (() => {});

  async function readOnce() {
    const sent = storedToken();
    const response = await fetch(path, {
      headers: { Accept: 'text/event-stream', ...authHeaders() },
      signal,
      cache: 'no-store',
    });
    if (response.status === 401) {
      await response.text().catch(() => '');
      if (storedToken() === sent) await askToken(tokenReason(sent));
      return { retryNow: true };
    }
    if (response.status === 404) {
      await response.text().catch(() => '');
      return { gone: true };
    }
    if (!response.ok) {
      await response.text().catch(() => '');
      const retryAfter = Number(response.headers.get('Retry-After'));
      return { retryAfterMs: Number.isFinite(retryAfter) && retryAfter > 0 ? retryAfter * 1000 : null,
               error: `HTTP ${response.status}` };
    }
    status('live', 'open');
    let ended = false;
    const parser = new SseParser(({ event, data }) => {
      let parsed;
      try {
        parsed = JSON.parse(data);
      } catch {
        return;  // not drcd's: ignored
      }
      if (event === 'deleted') ended = true;
      const handler = handlers[event];
      if (handler) handler(parsed);
    });
    const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
    for (;;) {
      const { value, done } = await reader.read();
      if (done) {
        parser.end();
        break;
      }
      parser.push(value);
      if (ended) {
        await reader.cancel();
        return { gone: true, deleted: true };
      }
    }
    return { opened: true, error: 'stream ended' };
  }

  (async () => {
    let backoffMs = 1000;
    while (!signal.aborted) {
      let outcome;
      try {
        outcome = await readOnce();
      } catch (error) {
        if (signal.aborted) break;
        outcome = { error: String(error.message || error) };
      }
      if (signal.aborted) break;
      if (outcome.gone) {
        status(outcome.deleted ? 'controller deleted' : 'controller not found', 'gone');
        return;
      }
      if (outcome.retryNow) continue;
      if (outcome.opened) backoffMs = 1000;  // it was up: start the backoff over
      const waitMs = outcome.retryAfterMs ?? backoffMs;
      status(`reconnecting in ${Math.round(waitMs / 1000)} s (${outcome.error})`, 'retrying');
      await sleep(waitMs, signal);
      backoffMs = Math.min(backoffMs * 2, 30000);
    }
    status('closed', 'closed');
  })();

  return { close: () => abort.abort() };
}
