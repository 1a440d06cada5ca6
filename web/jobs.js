// The jobs: the list (with thumbnails), the selected job's details and actions, and its live
// event stream. This module owns the jobs and the selection; others read them and listen.

import { api, fetchFile, jobPath, jobUrl } from "./api.js";
import { $, el, setText, showError, syncList } from "./dom.js";
import { followEvents } from "./events.js";
import {
  STOP_FORMATS,
  fmtChange,
  fmtDuration,
  fmtFireflies,
  fmtPercent,
  fmtSamples,
  fmtStopReason,
  fmtUnits,
  plural,
} from "./format.js";

const TERMINAL = new Set(["finished", "failed", "cancelled"]);
// A running job's thumbnail is fetched again at most this often; an ended job's once.
const THUMB_REFRESH_MS = 10_000;
// What a stat measures, where its name alone does not say.
const HINTS = {
  "Error est.": "Relative error (RMS standard error over mean) of the worst tile: noise left, not bias",
  Denoised: "The image version the denoised image shows: the denoiser follows the merges",
  Fireflies: "Pixels whose estimate rests on at most 2 effective samples of their 16 or more, with a spike brighter than the frame's mean",
  "Denoised change": "How much the denoised image changed (relMSE) the last time every pixel's samples doubled",
};

const jobs = new Map();
let selected = null;
let busy = false; // a job action is in flight: keep its buttons disabled
let watcher = null; // AbortController of the selected job's event stream
const listeners = [];

export const allJobs = () => [...jobs.values()];
export const getJob = (id) => jobs.get(id);
export const selectedJob = () => jobs.get(selected);

// listener(): called after any change to the jobs or the selection.
export function onJobsChange(listener) {
  listeners.push(listener);
}

function changed() {
  renderJobs();
  renderDetail();
  for (const listener of listeners) listener();
}

// A list poll that started before an event arrived may carry an older state: never go back.
function upsertJob(job) {
  const old = jobs.get(job.id);
  const backwards = old && TERMINAL.has(old.state) && !TERMINAL.has(job.state);
  if (!backwards && !(old && job.image_version < old.image_version)) jobs.set(job.id, job);
}

export async function refreshJobs() {
  const list = await api("/jobs");
  const ids = new Set(list.map((j) => j.id));
  for (const id of jobs.keys()) if (!ids.has(id)) forget(id);
  list.forEach(upsertJob);
  if (selected && !jobs.has(selected)) selectJob(null);
  else if (!selected && jobs.has(location.hash.slice(1))) selectJob(location.hash.slice(1));
  changed();
}

export function addJob(job) {
  upsertJob(job);
  selectJob(job.id);
}

function forget(id) {
  jobs.delete(id);
  const thumb = thumbs.get(id);
  if (thumb?.url) URL.revokeObjectURL(thumb.url);
  thumbs.delete(id);
}

function selectJob(id) {
  if (selected === id) return;
  selected = id;
  history.replaceState(null, "", id ? `#${id}` : location.pathname + location.search);
  watchJob(id);
  changed();
}

// ---------------------------------------------------------------- list and thumbnails

const thumbs = new Map(); // job id -> {version, at, url}
let thumbLoading = false;

// One thumbnail at a time: a list of many jobs costs one request after another, never a
// burst of them.
async function loadThumbs() {
  if (thumbLoading) return;
  const now = Date.now();
  const due = allJobs().find((job) => {
    const thumb = thumbs.get(job.id);
    if (job.image_version < 1 || thumb?.version === job.image_version) return false;
    if (!thumb) return true;
    // An ended job's final image at once; a running one's, or after a failure (a private
    // farm before the key is given), not more often than every THUMB_REFRESH_MS.
    return (TERMINAL.has(job.state) && !thumb.failed) || now - thumb.at >= THUMB_REFRESH_MS;
  });
  if (!due) return;
  thumbLoading = true;
  const version = due.image_version;
  try {
    const blob = await (await fetchFile(jobUrl(due.id, `image.png?v=${version}`))).blob();
    const old = thumbs.get(due.id);
    if (old?.url) URL.revokeObjectURL(old.url);
    if (jobs.has(due.id)) thumbs.set(due.id, { version, at: Date.now(), url: URL.createObjectURL(blob) });
  } catch {
    if (jobs.has(due.id)) thumbs.set(due.id, { ...thumbs.get(due.id), failed: true, at: Date.now() });
  } finally {
    thumbLoading = false;
  }
  renderJobs();
  loadThumbs();
}

function createJobRow() {
  return el(
    "button",
    { type: "button", className: "job-row" },
    el("img", { className: "thumb", alt: "" }),
    el("span", { className: "job-name" }),
    el("span", { className: "job-state badge" }),
    el("progress", { max: 1, value: 0 }),
    el("span", { className: "job-meta" }),
  );
}

function updateJobRow(row, job) {
  row.dataset.jobId = job.id;
  row.dataset.state = job.state;
  row.classList.toggle("selected", job.id === selected);
  const thumb = row.querySelector(".thumb");
  const url = thumbs.get(job.id)?.url;
  thumb.hidden = !url;
  if (url && thumb.src !== url) thumb.src = url;
  setText(row.querySelector(".job-name"), job.name || job.id);
  setText(row.querySelector(".job-state"), job.state);
  row.querySelector("progress").value = job.progress;
  const ended = TERMINAL.has(job.state);
  const parts = ended
    ? [fmtStopReason(job), `took ${fmtDuration(job.elapsed)}`]
    : [fmtSamples(job), `ETA ${fmtDuration(job.eta)}`];
  if (job.error_estimate != null) parts.push(`err ${fmtPercent(job.error_estimate)}`);
  setText(row.querySelector(".job-meta"), parts.join(" · "));
}

function renderJobs() {
  const sorted = allJobs().sort((a, b) => b.created_at - a.created_at);
  syncList($("job-list"), sorted, (j) => j.id, createJobRow, updateJobRow);
  loadThumbs();
}

// ---------------------------------------------------------------- the selected job

function renderDetail() {
  const job = selectedJob();
  const st = job?.state;
  $("pause-button").disabled = busy || !(st === "queued" || st === "running");
  $("resume-button").disabled = busy || st !== "paused";
  $("cancel-button").disabled = busy || !job || TERMINAL.has(st);
  $("delete-button").disabled = busy || !job;
  setText($("job-title"), job ? job.name || job.id : "No job selected");

  if (!job) {
    $("job-stats").replaceChildren();
    $("job-error").hidden = true;
    $("chunk-errors").hidden = true;
    return;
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
    ["Ended", fmtStopReason(job) ?? "—"],
    ["Progress", fmtPercent(job.progress)],
    ["Elapsed", fmtDuration(job.elapsed)],
    ["ETA", TERMINAL.has(job.state) ? "—" : fmtDuration(job.eta)],
    ["Error est.", fmtPercent(job.error_estimate)],
    ["Fireflies", fmtFireflies(job.fireflies)],
    ["Chunks", `${c.done}/${c.issued} done, ${c.in_flight} in flight, ${c.failed} failed`],
    ["Image", `${s.width}×${s.height}, ${s.integrator}`],
    ["Mode", chunking],
    ["Stop at", stopRule || "scene spp"],
    ["Cost", `${job.cost.pixel_samples.toLocaleString()} pixel samples, ${fmtUnits(job.cost.memory_bytes, "B")} held`],
    ["Priority", String(job.priority)],
  ];
  if (job.denoise) {
    const shown = job.denoised_version == null ? "not yet" : `version ${job.denoised_version} of ${job.image_version}`;
    stats.push(["Denoised", job.denoise_error ? `failed: ${job.denoise_error}` : shown]);
    stats.push(["Denoised change", fmtChange(job.denoised_change)]);
  }
  $("job-stats").replaceChildren(
    ...stats.map(([k, v]) =>
      el("div", {}, el("dt", { textContent: k, title: HINTS[k] ?? "" }), el("dd", { textContent: v })),
    ),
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
  busy = true;
  renderDetail();
  try {
    if (action === "delete") {
      await api(jobPath(job.id), { method: "DELETE" });
      forget(job.id);
      selectJob(null);
    } else {
      upsertJob(await api(`${jobPath(job.id)}/${action}`, { method: "POST" }));
      if (action === "resume") watchJob(job.id);
    }
  } catch (err) {
    showError(`${action[0].toUpperCase()}${action.slice(1)} failed`, err);
  } finally {
    busy = false;
    changed();
  }
}

// ---------------------------------------------------------------- live events

export function watchJob(id) {
  watcher?.abort();
  watcher = null;
  const job = jobs.get(id);
  if (!job || TERMINAL.has(job.state)) return;
  watcher = new AbortController();
  followEvents(id, watcher.signal, (type, payload) => onJobEvent(id, type, payload), () =>
    TERMINAL.has(jobs.get(id)?.state),
  );
}

function onJobEvent(id, type, payload) {
  if (type === "image") {
    const job = jobs.get(id);
    if (!job) return;
    job.image_version = Math.max(job.image_version, payload.image_version);
    job.samples_done = payload.samples_done;
  } else if (["progress", "finished", "failed", "cancelled"].includes(type)) {
    upsertJob(payload);
  } else {
    return;
  }
  changed();
}

export function setupJobs() {
  $("job-list").addEventListener("click", (e) => {
    const row = e.target.closest(".job-row");
    if (!row) return;
    selectJob(row.dataset.jobId);
    // In a narrow window the list is below the image: bring the image back into view.
    $("stage").scrollIntoView({ block: "nearest" });
  });
  for (const action of ["pause", "resume", "cancel", "delete"]) {
    $(`${action}-button`).addEventListener("click", () => jobAction(action));
  }
}
