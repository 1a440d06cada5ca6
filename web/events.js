// A job's server-sent events, read with fetch() rather than EventSource so that the
// Authorization header can be sent.

import { ApiError, API, authHeaders, errorDetail, jobPath } from "./api.js";
import { showError } from "./dom.js";

const RETRY_MS = 2000;

// Incremental text/event-stream parser (WHATWG rules): lines end in \n, \r or \r\n, a blank line
// dispatches the event, ":" starts a comment. `reset` drops a half-received event after a drop but
// keeps the last event id and retry delay for the reconnect.
class SseParser {
  #buffer = "";
  #type = "";
  #data = [];
  lastEventId = "";
  retry = RETRY_MS;

  constructor(onEvent) {
    this.onEvent = onEvent;
  }

  feed(text) {
    this.#buffer += text;
    const eol = /\r\n|\r|\n/g;
    let start = 0;
    for (let m; (m = eol.exec(this.#buffer)); ) {
      if (m[0] === "\r" && eol.lastIndex === this.#buffer.length) break; // may be half of a \r\n
      this.#line(this.#buffer.slice(start, m.index));
      start = eol.lastIndex;
    }
    this.#buffer = this.#buffer.slice(start);
  }

  reset() {
    this.#buffer = "";
    this.#type = "";
    this.#data = [];
  }

  #line(line) {
    if (line === "") {
      if (this.#data.length) this.onEvent(this.#type || "message", this.#data.join("\n"));
      this.#type = "";
      this.#data = [];
      return;
    }
    if (line.startsWith(":")) return;
    const colon = line.indexOf(":");
    const field = colon < 0 ? line : line.slice(0, colon);
    const value = colon < 0 ? "" : line.slice(colon + (line[colon + 1] === " " ? 2 : 1));
    if (field === "event") this.#type = value;
    else if (field === "data") this.#data.push(value);
    else if (field === "id" && !value.includes("\0")) this.lastEventId = value;
    else if (field === "retry" && /^\d+$/.test(value)) this.retry = Number(value);
  }
}

function sleep(ms, signal) {
  return new Promise((resolve) => {
    const timer = setTimeout(resolve, ms);
    signal.addEventListener("abort", () => (clearTimeout(timer), resolve()), { once: true });
  });
}

// Follows job `id` until `signal` aborts or `ended()` says the job is over, reconnecting with
// back-off; each event goes to onEvent(type, payload).
export async function followEvents(id, signal, onEvent, ended) {
  const parser = new SseParser((type, data) => onEvent(type, JSON.parse(data)));
  let failures = 0;
  while (!signal.aborted) {
    parser.reset();
    try {
      const headers = authHeaders({ Accept: "text/event-stream" });
      if (parser.lastEventId) headers["Last-Event-ID"] = parser.lastEventId;
      const res = await fetch(`${API}${jobPath(id)}/events`, { headers, signal, cache: "no-store" });
      if (!res.ok) throw new ApiError(res.status, await errorDetail(res));
      failures = 0;
      const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
      for (let r; !(r = await reader.read()).done; ) parser.feed(r.value);
    } catch (err) {
      if (signal.aborted) return;
      if (err.status === 404) return; // deleted: the list poll drops it
      if (err.status && err.status < 500) {
        showError("Live updates stopped", err); // a bad token does not fix itself
        return;
      }
      failures += 1;
    }
    if (ended()) return; // the server ends the stream when the job is done
    await sleep(Math.min(parser.retry * 2 ** failures, 30000), signal);
  }
}
