// fiiRay farm viewer: one ES module, no framework, no build step.
// API paths are relative so the page also works behind a path prefix.

const API = "api/v1";
const POLL_MS = 2000;
const PREVIEW_DEBOUNCE_MS = 150;
const TOKEN_KEY = "fiiray.token";
const TERMINAL = new Set(["finished", "failed", "cancelled"]);

const $ = (id) => document.getElementById(id);

const state = {
  jobs: new Map(),
  scenes: new Map(),
  workers: [],
  selected: null,
  busy: false, // a job action is in flight: keep its buttons disabled
};

// ---------------------------------------------------------------- HTTP

class ApiError extends Error {
  constructor(status, detail) {
    super(`HTTP ${status}: ${formatDetail(detail)}`);
    this.status = status;
  }
}

function formatDetail(detail) {
  if (typeof detail === "string") return detail;
  if (Array.isArray(detail)) {
    // FastAPI validation errors: [{loc: ["body", "stop", "spp"], msg}, ...]
    return detail
      .map((d) => {
        const loc = (d.loc ?? []).filter((part, i) => i > 0 || part !== "body").join(".");
        return loc ? `${loc}: ${d.msg}` : d.msg;
      })
      .join("; ");
  }
  return JSON.stringify(detail);
}

async function errorDetail(res) {
  const text = await res.text();
  try {
    return JSON.parse(text).detail ?? text;
  } catch {
    return text || res.statusText;
  }
}

function authHeaders(headers = {}) {
  const token = $("token").value.trim();
  return token ? { ...headers, Authorization: `Bearer ${token}` } : headers;
}

async function api(path, { method = "GET", json, body } = {}) {
  const headers = authHeaders(json === undefined ? {} : { "Content-Type": "application/json" });
  if (json !== undefined) body = JSON.stringify(json);
  const res = await fetch(`${API}${path}`, { method, headers, body });
  if (!res.ok) throw new ApiError(res.status, await errorDetail(res));
  return res.status === 204 ? null : res.json();
}

const jobPath = (id) => `/jobs/${encodeURIComponent(id)}`;

// Images come through fetch() as well: an <img src> or a link cannot send the Authorization
// header, which a farm that keeps its reads private (FIIRAY_PUBLIC_READ=false) requires.
async function fetchImage(url) {
  const res = await fetch(url, { headers: authHeaders(), cache: "no-store" });
  if (!res.ok) throw new ApiError(res.status, await errorDetail(res));
  return res.blob();
}

// ---------------------------------------------------------------- formatting

function fmtDuration(s) {
  if (s == null) return "—";
  if (s < 60) return `${s.toFixed(s < 10 ? 1 : 0)} s`;
  const m = Math.floor(s / 60);
  if (m < 60) return `${m} min ${String(Math.floor(s % 60)).padStart(2, "0")} s`;
  return `${Math.floor(m / 60)} h ${String(m % 60).padStart(2, "0")} min`;
}

const fmtPercent = (x) => (x == null ? "—" : `${(x * 100).toFixed(x < 0.1 ? 2 : 1)} %`);
const fmtNumber = (x) => (Number.isInteger(x) ? String(x) : x.toFixed(1));
const plural = (n, word) => `${n.toLocaleString()} ${word}${n === 1 ? "" : "s"}`;

function fmtUnits(x, unit) {
  const [scale, prefix] = x >= 1e9 ? [1e9, "G"] : x >= 1e6 ? [1e6, "M"] : x >= 1e3 ? [1e3, "k"] : [1, ""];
  return `${(x / scale).toFixed(scale === 1 ? 0 : 1)} ${prefix}${unit}`;
}

const fmtSamples = (job) => `${fmtNumber(job.samples_done)} / ${job.settings.spp ?? "?"} spp`;

// ---------------------------------------------------------------- DOM helpers

function el(tag, props = {}, ...children) {
  const node = Object.assign(document.createElement(tag), props);
  node.append(...children);
  return node;
}

function setText(node, text) {
  if (node.textContent !== text) node.textContent = text;
}

// Keyed update: rows are reused so clicks, focus and hover survive the 2 s refresh.
function syncList(container, items, key, create, update) {
  const existing = new Map([...container.children].map((row) => [row.dataset.key, row]));
  items.forEach((item, i) => {
    const k = key(item);
    let row = existing.get(k);
    if (!row) {
      row = create(item);
      row.dataset.key = k;
    }
    existing.delete(k);
    update(row, item);
    if (container.children[i] !== row) container.insertBefore(row, container.children[i] ?? null);
  });
  for (const row of existing.values()) row.remove();
}

let bannerTimer;
function showError(context, err) {
  const banner = $("error-banner");
  banner.querySelector(".banner-text").textContent = `${context} — ${err.message}`;
  banner.hidden = false;
  clearTimeout(bannerTimer);
  bannerTimer = setTimeout(() => (banner.hidden = true), 15000);
}

function setConnection(ok, title) {
  $("conn").classList.toggle("bad", !ok);
  $("conn").title = title;
}

// ---------------------------------------------------------------- scenes

async function loadScenes(selectId) {
  const scenes = (await api("/scenes")).sort((a, b) => b.uploaded_at - a.uploaded_at);
  state.scenes = new Map(scenes.map((s) => [s.id, s]));
  const select = $("scene-select");
  const keep = selectId ?? select.value;
  select.replaceChildren(
    ...(scenes.length
      ? scenes.map((s) => el("option", { value: s.id, textContent: `${s.filename} · ${s.scene_file}` }))
      : [el("option", { value: "", textContent: "No scenes yet" })]),
  );
  if (state.scenes.has(keep)) select.value = keep;
  showSceneDefaults();
}

// The scene's own settings become the placeholders of the fields left empty to use them.
function showSceneDefaults() {
  const scene = state.scenes.get($("scene-select").value);
  const s = scene?.info?.settings ?? {};
  const placeholders = {
    width: s.width,
    height: s.height,
    "max-depth": s.max_depth,
    seed: s.seed,
    spp: s.spp,
  };
  for (const [id, value] of Object.entries(placeholders)) $(id).placeholder = value ?? "";
  $("integrator-default").textContent = s.integrator ? `scene default (${s.integrator})` : "scene default";
  $("name").placeholder = scene ? scene.scene_file.split("/").pop().replace(/\.xml$/i, "") : "";
  const info = scene?.info ?? {};
  $("scene-info").textContent = scene
    ? [
        s.width && `${s.width}×${s.height}`,
        s.spp && `${s.spp} spp`,
        info.triangles != null && plural(info.triangles, "triangle"),
        info.lights != null && plural(info.lights, "light") + lightKinds(info.light_types),
        fmtUnits(scene.size_bytes, "B"),
      ]
        .filter(Boolean)
        .join(" · ")
    : "";
}

// " (1 image, 3 spot)": what kinds of light a scene holds.
function lightKinds(types) {
  const kinds = Object.entries(types ?? {}).map(([kind, n]) => `${n} ${kind}`);
  return kinds.length ? ` (${kinds.join(", ")})` : "";
}

async function uploadScene() {
  const input = $("scene-file");
  const file = input.files[0];
  if (!file) {
    showError("Upload", new Error("choose a scene file first"));
    return;
  }
  const button = $("upload-button");
  button.disabled = true;
  $("upload-status").textContent = `Uploading ${file.name}…`;
  try {
    const form = new FormData();
    form.append("file", file);
    const scene = await api("/scenes", { method: "POST", body: form });
    await loadScenes(scene.id);
    $("upload-status").textContent = `Uploaded ${scene.filename} (${fmtUnits(scene.size_bytes, "B")})`;
    input.value = "";
  } catch (err) {
    $("upload-status").textContent = "Upload failed";
    showError("Upload failed", err);
  } finally {
    button.disabled = false;
  }
}

// ---------------------------------------------------------------- job submission

function numberField(id) {
  const value = $(id).valueAsNumber;
  return Number.isFinite(value) ? value : undefined;
}

// Empty fields are left out so the scene's (or the API's) defaults apply.
function jobRequest() {
  const seed = $("seed").value.trim();
  const stop = {
    spp: numberField("spp"),
    time_limit: numberField("time-limit"),
    target_error: numberField("target-error"),
  };
  return {
    scene_id: $("scene-select").value,
    name: $("name").value.trim() || undefined,
    width: numberField("width"),
    height: numberField("height"),
    integrator: $("integrator").value || undefined,
    max_depth: numberField("max-depth"),
    // Seeds go up to 2**64, past a double's exact integers: send the digits as they are typed.
    seed: seed ? (JSON.rawJSON?.(BigInt(seed).toString()) ?? Number(seed)) : undefined,
    pssmlt: $("integrator").value === "pssmlt" ? { integrator: $("pssmlt-integrator").value } : undefined,
    mode: $("mode").value || undefined,
    tile_size: numberField("tile-size"),
    samples_per_chunk: numberField("samples-per-chunk"),
    stop,
    priority: numberField("priority"),
  };
}

async function submitJob(event) {
  event.preventDefault();
  const button = $("submit-button");
  button.disabled = true;
  try {
    const job = await api("/jobs", { method: "POST", json: jobRequest() });
    upsertJob(job);
    renderJobs();
    selectJob(job.id);
  } catch (err) {
    showError("Submit failed", err);
  } finally {
    button.disabled = false;
  }
}

// ---------------------------------------------------------------- jobs

// A list poll that started before an event arrived may carry an older state: never go back.
function upsertJob(job) {
  const old = state.jobs.get(job.id);
  const backwards = old && TERMINAL.has(old.state) && !TERMINAL.has(job.state);
  if (!backwards && !(old && job.image_version < old.image_version)) state.jobs.set(job.id, job);
}

async function refreshJobs() {
  const jobs = await api("/jobs");
  const ids = new Set(jobs.map((j) => j.id));
  for (const id of state.jobs.keys()) if (!ids.has(id)) state.jobs.delete(id);
  jobs.forEach(upsertJob);
  if (state.selected && !state.jobs.has(state.selected)) selectJob(null);
  else if (!state.selected && state.jobs.has(location.hash.slice(1))) selectJob(location.hash.slice(1));
  renderJobs();
  renderDetail();
  requestPreview();
}

function createJobRow() {
  return el(
    "button",
    { type: "button", className: "job-row" },
    el("span", { className: "job-name" }),
    el("span", { className: "job-state badge" }),
    el("progress", { max: 1, value: 0 }),
    el("span", { className: "job-meta" }),
  );
}

function updateJobRow(row, job) {
  row.dataset.jobId = job.id;
  row.dataset.state = job.state;
  row.classList.toggle("selected", job.id === state.selected);
  setText(row.querySelector(".job-name"), job.name || job.id);
  setText(row.querySelector(".job-state"), job.state);
  row.querySelector("progress").value = job.progress;
  const timing = TERMINAL.has(job.state) ? `took ${fmtDuration(job.elapsed)}` : `ETA ${fmtDuration(job.eta)}`;
  const parts = [fmtSamples(job), timing];
  if (job.error_estimate != null) parts.push(`err ${fmtPercent(job.error_estimate)}`);
  setText(row.querySelector(".job-meta"), parts.join(" · "));
}

function renderJobs() {
  const jobs = [...state.jobs.values()].sort((a, b) => b.created_at - a.created_at);
  syncList($("job-list"), jobs, (j) => j.id, createJobRow, updateJobRow);
  renderSummary();
}

function renderSummary() {
  const count = (st) => [...state.jobs.values()].filter((j) => j.state === st).length;
  const live = state.workers.filter((w) => w.state !== "gone").length;
  const text = `${count("running")} running · ${count("queued")} queued · ${plural(live, "worker")}`;
  setText($("summary"), text);
}

const selectedJob = () => state.jobs.get(state.selected);

function selectJob(id) {
  if (state.selected === id) return;
  state.selected = id;
  history.replaceState(null, "", id ? `#${id}` : location.pathname + location.search);
  preview.shown = "";
  preview.failed = "";
  $("preview").hidden = true;
  renderJobs();
  renderDetail();
  watchJob(id);
  requestPreview();
}

const STOP_FORMATS = {
  spp: (v) => `${v} spp`,
  time_limit: fmtDuration,
  target_error: (v) => `err ${fmtPercent(v)}`,
};

function renderDetail() {
  const job = selectedJob();
  const st = job?.state;
  $("pause-button").disabled = state.busy || !(st === "queued" || st === "running");
  $("resume-button").disabled = state.busy || st !== "paused";
  $("cancel-button").disabled = state.busy || !job || TERMINAL.has(st);
  $("delete-button").disabled = state.busy || !job;
  setText($("job-title"), job ? job.name || job.id : "No job selected");
  updateDownloads();

  if (!job) {
    $("job-stats").replaceChildren();
    $("job-error").hidden = true;
    $("chunk-errors").hidden = true;
    setText($("placeholder"), "Select a job to see its image");
    return;
  }
  if (!preview.shown) {
    setText($("placeholder"), job.image_version > 0 ? "Loading…" : "Waiting for the first samples…");
  }

  const s = job.settings;
  const stopRule = Object.entries(STOP_FORMATS)
    .filter(([k]) => job.stop[k] != null)
    .map(([k, format]) => format(job.stop[k]))
    .join(", ");
  const chunking =
    job.mode === "tiles"
      ? `tiles ${job.tile_size}px, ${job.samples_per_chunk} spp/chunk`
      : `progressive, ${job.samples_per_chunk} spp/pass`;
  const c = job.chunks;
  const stats = [
    ["State", job.state],
    ["Owner", job.owner],
    ["Samples", fmtSamples(job)],
    ["Progress", fmtPercent(job.progress)],
    ["Elapsed", fmtDuration(job.elapsed)],
    ["ETA", TERMINAL.has(job.state) ? "—" : fmtDuration(job.eta)],
    ["Error est.", fmtPercent(job.error_estimate)],
    ["Chunks", `${c.done}/${c.issued} done, ${c.in_flight} in flight, ${c.failed} failed`],
    ["Image", `${s.width}×${s.height}, ${s.integrator}`],
    ["Mode", chunking],
    ["Stop", stopRule || "scene spp"],
    ["Cost", `${job.cost.pixel_samples.toLocaleString()} pixel samples, ${(job.cost.memory_bytes / 2 ** 20).toFixed(1)} MiB held`],
    ["Priority", String(job.priority)],
  ];
  $("job-stats").replaceChildren(
    ...stats.map(([k, v]) => el("div", {}, el("dt", { textContent: k }), el("dd", { textContent: v }))),
  );

  $("job-error").hidden = !job.error;
  setText($("job-error"), job.error ?? "");
  const errors = job.chunk_errors;
  const box = $("chunk-errors");
  box.hidden = errors.length === 0;
  setText(box.querySelector("summary"), plural(errors.length, "chunk error"));
  box.querySelector("ul").replaceChildren(
    ...errors.map((e) => {
      const when = new Date(e.at * 1000).toLocaleTimeString();
      const where = `${when} ${e.chunk_id} on ${e.worker} (attempt ${e.attempt}) `;
      return el("li", {}, el("span", { className: "dim", textContent: where }), e.error);
    }),
  );
}

async function jobAction(action) {
  const job = selectedJob();
  if (!job || (action === "delete" && !confirm(`Delete job “${job.name || job.id}” and its image?`))) return;
  state.busy = true;
  renderDetail();
  try {
    if (action === "delete") {
      await api(jobPath(job.id), { method: "DELETE" });
      state.jobs.delete(job.id);
      selectJob(null);
    } else {
      upsertJob(await api(`${jobPath(job.id)}/${action}`, { method: "POST" }));
      if (action === "resume") watchJob(job.id);
    }
  } catch (err) {
    showError(`${action[0].toUpperCase()}${action.slice(1)} failed`, err);
  } finally {
    state.busy = false;
    renderJobs();
    renderDetail();
  }
}

// ---------------------------------------------------------------- preview image

const preview = { shown: "", loading: "", failed: "" };

function imageParams() {
  const params = new URLSearchParams({ exposure: $("exposure").value });
  if ($("gamma-srgb").getAttribute("aria-pressed") === "false") params.set("gamma", $("gamma").value);
  return params;
}

function previewUrl(job) {
  const params = imageParams();
  params.set("v", job.image_version); // a new URL per version: no stale cache hits
  return `${API}${jobPath(job.id)}/image.png?${params}`;
}

// At most one load in flight; when it ends the newest wanted URL is loaded, so a burst of image
// events costs one extra request, not one each. The visible <img> only switches to a decoded
// image, shown from a blob: URL (the API URL it came from is its data-source).
async function loadPreview(job, url) {
  const objectUrl = URL.createObjectURL(await fetchImage(url));
  try {
    const img = new Image();
    img.src = objectUrl;
    await img.decode();
  } catch (err) {
    URL.revokeObjectURL(objectUrl);
    throw err;
  }
  if (job.id !== state.selected) {
    URL.revokeObjectURL(objectUrl);
    return;
  }
  const shown = $("preview");
  const old = shown.src;
  shown.src = objectUrl;
  shown.dataset.source = url;
  shown.hidden = false;
  preview.shown = url;
  if (old.startsWith("blob:")) URL.revokeObjectURL(old); // one image's memory, not every version's
}

function requestPreview() {
  const job = selectedJob();
  if (!job || job.image_version < 1 || preview.loading) return; // version 0: nothing merged yet
  const url = previewUrl(job);
  if (url === preview.shown || url === preview.failed) return;
  preview.loading = url;
  loadPreview(job, url)
    .catch(() => (preview.failed = url))
    .finally(() => {
      preview.loading = "";
      requestPreview();
    });
}

// A click on PNG or EXR: fetched with the token, then saved from a blob: URL under the link's
// download name. The link keeps the API URL as its href, to copy or open on a public farm.
async function downloadImage(event) {
  const link = event.currentTarget;
  event.preventDefault();
  if (!link.href) return; // disabled: no image yet
  try {
    const objectUrl = URL.createObjectURL(await fetchImage(link.href));
    const save = document.createElement("a");
    save.href = objectUrl;
    save.download = link.download;
    save.click();
    // The download has started reading the blob once click() returned; freeing it at once
    // could still cut it short in some browsers, so a little later.
    setTimeout(() => URL.revokeObjectURL(objectUrl), 60_000);
  } catch (err) {
    showError(`Downloading ${link.download} failed`, err);
  }
}

function updateDownloads() {
  const job = selectedJob();
  const ready = job && job.image_version > 0;
  const links = {
    "download-png": ready && `${API}${jobPath(job.id)}/image.png?${imageParams()}`,
    "download-exr": ready && `${API}${jobPath(job.id)}/image.exr`,
  };
  for (const [id, href] of Object.entries(links)) {
    const a = $(id);
    a.classList.toggle("disabled", !href);
    a.setAttribute("aria-disabled", String(!href));
    if (href) {
      a.href = href;
      a.download = `${job.name || job.id}.${id.slice(-3)}`;
    } else {
      a.removeAttribute("href");
    }
  }
}

let previewTimer;
function onToneChange() {
  setText($("exposure-value"), Number($("exposure").value).toFixed(1));
  const srgb = $("gamma-srgb").getAttribute("aria-pressed") === "true";
  setText($("gamma-value"), srgb ? "sRGB" : Number($("gamma").value).toFixed(2));
  $("gamma").classList.toggle("inactive", srgb);
  updateDownloads();
  clearTimeout(previewTimer);
  previewTimer = setTimeout(requestPreview, PREVIEW_DEBOUNCE_MS);
}

// ---------------------------------------------------------------- server-sent events

// Incremental text/event-stream parser (WHATWG rules): lines end in \n, \r or \r\n, a blank line
// dispatches the event, ":" starts a comment. `reset` drops a half-received event after a drop but
// keeps the last event id and retry delay for the reconnect.
class SseParser {
  #buffer = "";
  #type = "";
  #data = [];
  lastEventId = "";
  retry = POLL_MS;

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

let watcher = null; // AbortController of the selected job's event stream

function watchJob(id) {
  watcher?.abort();
  watcher = null;
  const job = state.jobs.get(id);
  if (!job || TERMINAL.has(job.state)) return;
  watcher = new AbortController();
  followEvents(id, watcher.signal);
}

function sleep(ms, signal) {
  return new Promise((resolve) => {
    const timer = setTimeout(resolve, ms);
    signal.addEventListener("abort", () => (clearTimeout(timer), resolve()), { once: true });
  });
}

// fetch() instead of EventSource so that the Authorization header can be sent.
async function followEvents(id, signal) {
  const parser = new SseParser((type, data) => onJobEvent(id, type, JSON.parse(data)));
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
    if (TERMINAL.has(state.jobs.get(id)?.state)) return; // the server ends the stream when done
    await sleep(Math.min(parser.retry * 2 ** failures, 30000), signal);
  }
}

function onJobEvent(id, type, payload) {
  if (type === "image") {
    const job = state.jobs.get(id);
    if (!job) return;
    job.image_version = Math.max(job.image_version, payload.image_version);
    job.samples_done = payload.samples_done;
  } else if (["progress", "finished", "failed", "cancelled"].includes(type)) {
    upsertJob(payload);
  } else {
    return;
  }
  renderJobs();
  if (id === state.selected) {
    renderDetail();
    requestPreview();
  }
}

// ---------------------------------------------------------------- workers

const WORKER_ORDER = { rendering: 0, idle: 1, gone: 2 };

function createWorkerRow() {
  return el(
    "div",
    { className: "worker-row" },
    el("span", { className: "worker-name" }),
    el("span", { className: "worker-state badge" }),
    el("span", { className: "worker-meta" }),
  );
}

function updateWorkerRow(row, w) {
  row.dataset.state = w.state;
  setText(row.querySelector(".worker-name"), w.id);
  setText(row.querySelector(".worker-state"), w.state);
  const parts = [w.host, `${w.cores} cores / ${w.threads} threads`];
  if (w.state === "rendering" && w.current_job) {
    const job = state.jobs.get(w.current_job);
    parts.push(`on ${job?.name || w.current_job}`);
  }
  if (w.samples_per_second > 0 && w.state !== "gone") parts.push(fmtUnits(w.samples_per_second, "samples/s"));
  setText(row.querySelector(".worker-meta"), parts.join(" · "));
}

async function refreshWorkers() {
  state.workers = (await api("/workers")).sort(
    (a, b) => WORKER_ORDER[a.state] - WORKER_ORDER[b.state] || a.id.localeCompare(b.id),
  );
  syncList($("workers"), state.workers, (w) => w.id, createWorkerRow, updateWorkerRow);
  setText($("worker-count"), String(state.workers.filter((w) => w.state !== "gone").length));
  renderSummary();
}

// ---------------------------------------------------------------- polling and start-up

let pollErrors = 0; // pollers failing right now; the banner shows only the first failure of a run

function poll(refresh, context) {
  let failing = false;
  const tick = async () => {
    if (!document.hidden) {
      try {
        await refresh();
        if (failing) pollErrors -= 1;
        failing = false;
      } catch (err) {
        if (!failing) {
          pollErrors += 1;
          showError(context, err);
        }
        failing = true;
      }
      setConnection(pollErrors === 0, pollErrors === 0 ? "Connected" : "API unreachable or refusing");
    }
    setTimeout(tick, POLL_MS);
  };
  tick();
}

function start() {
  const token = $("token");
  token.value = localStorage.getItem(TOKEN_KEY) ?? "";
  token.addEventListener("input", () => localStorage.setItem(TOKEN_KEY, token.value.trim()));
  // Reads may need the token too (when the farm is not public): reread, and restart the stream.
  token.addEventListener("change", () => {
    loadScenes().catch((err) => showError("Loading scenes failed", err));
    watchJob(state.selected);
    preview.failed = ""; // refused without the token, maybe: try the image again
    requestPreview();
  });

  $("upload-button").addEventListener("click", uploadScene);
  $("scene-select").addEventListener("change", showSceneDefaults);
  $("mode").addEventListener("change", () => {
    $("samples-per-chunk").placeholder = $("mode").value === "progressive" ? "4" : "16"; // the API's defaults
  });
  $("job-form").addEventListener("submit", submitJob);
  $("job-list").addEventListener("click", (e) => {
    const row = e.target.closest(".job-row");
    if (row) selectJob(row.dataset.jobId);
  });
  for (const action of ["pause", "resume", "cancel", "delete"]) {
    $(`${action}-button`).addEventListener("click", () => jobAction(action));
  }

  $("download-png").addEventListener("click", downloadImage);
  $("download-exr").addEventListener("click", downloadImage);
  $("exposure").addEventListener("input", onToneChange);
  $("exposure").addEventListener("dblclick", () => {
    $("exposure").value = "0";
    onToneChange();
  });
  $("gamma").addEventListener("input", () => {
    $("gamma-srgb").setAttribute("aria-pressed", "false");
    onToneChange();
  });
  $("gamma").addEventListener("dblclick", () => {
    $("gamma-srgb").setAttribute("aria-pressed", "true");
    onToneChange();
  });
  $("gamma-srgb").addEventListener("click", (e) => {
    const pressed = e.currentTarget.getAttribute("aria-pressed") === "true";
    e.currentTarget.setAttribute("aria-pressed", String(!pressed));
    onToneChange();
  });
  document.querySelector("#error-banner .banner-close").addEventListener("click", () => {
    $("error-banner").hidden = true;
  });

  loadScenes().catch((err) => showError("Loading scenes failed", err));
  poll(refreshJobs, "Loading jobs failed");
  poll(refreshWorkers, "Loading workers failed");
  onToneChange();
  renderDetail();
}

start();
