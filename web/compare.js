// A/B comparison: the selected job (A) left of a split and, right of it, another job of the
// same size or a snapshot of A taken earlier (two moments of one job), tone-mapped alike.
// This module owns B and the split.

import { fetchFloatImage } from "./api.js";
import { $, el, showError } from "./dom.js";

const SNAPSHOT = "snapshot"; // the select's value for "A as it was"; job ids are hex
const b = { job: null, version: 0, rgb: null, busy: false }; // job: a job id, SNAPSHOT or null
let jobA = null;
let choices = []; // the jobs B may be
let offered = null; // the choices the select holds: rebuilt only when they change (it may be open)
let redraw = () => {};
let shownA = () => null; // the image A is on the canvas: {job, version, rgb}

const sizeOf = (job) => `${job.settings.width}×${job.settings.height}`;

function shown(label) {
  if (label) $("compare").dataset.shown = label;
  else delete $("compare").dataset.shown;
}

function choose(id) {
  Object.assign(b, { job: id || null, version: 0, rgb: null });
  $("compare").value = id ?? "";
  shown(null);
  if (b.job === SNAPSHOT) {
    const a = shownA();
    // Preview replaces A's array at each new version and never writes into one: holding it
    // holds this moment.
    Object.assign(b, { version: a.version, rgb: a.rgb });
    shown(`${SNAPSHOT}@${a.version}`);
  }
  $("split").hidden = !b.job;
  redraw();
  const job = choices.find((j) => j.id === b.job);
  if (job) loadB(job);
}

// B's newest image, one request at a time (a running B refreshes as A does).
async function loadB(job) {
  if (b.busy || job.image_version <= b.version) return;
  b.busy = true;
  try {
    const { rgb } = await fetchFloatImage(job.id, job.image_version);
    if (b.job !== job.id) return;
    Object.assign(b, { version: job.image_version, rgb });
    shown(`${job.id}@${job.image_version}`);
    redraw();
  } catch (err) {
    showError("Loading the image to compare failed", err);
    choose(null);
  } finally {
    b.busy = false;
  }
}

// Offers a snapshot of A and the jobs with an image of A's size; called whenever the jobs or
// the selection change.
export function offerComparisons(selected, jobs) {
  if (selected?.id !== jobA?.id && b.job) choose(null);
  jobA = selected;
  choices = selected
    ? jobs.filter((j) => j.id !== selected.id && j.image_version > 0 && sizeOf(j) === sizeOf(selected))
    : [];
  const snapshot = selected?.image_version > 0;
  const key = [snapshot, ...choices.map((j) => `${j.id} ${j.name}`)].join("\n");
  const select = $("compare");
  if (key !== offered) {
    offered = key;
    select.replaceChildren(
      el("option", { value: "", textContent: "Compare: off" }),
      ...(snapshot ? [el("option", { value: SNAPSHOT, textContent: "B: this job as it is now" })] : []),
      ...choices.map((j) => el("option", { value: j.id, textContent: `B: ${j.name || j.id}` })),
    );
    select.value = b.job ?? "";
  }
  select.disabled = !snapshot && choices.length === 0;
  if (b.job === SNAPSHOT) return;
  const jobB = choices.find((j) => j.id === b.job);
  if (b.job && !jobB) choose(null); // deleted, or A changed size
  else if (jobB) loadB(jobB);
}

// What the canvas shows right of the split, or null: {rgb, split} with split in [0, 1].
export function comparison() {
  return b.rgb ? { rgb: b.rgb, split: Number($("split").value) } : null;
}

// onChange(): B or the split changed. current(): the image A is, or null before it loaded.
export function setupCompare(onChange, current) {
  redraw = onChange;
  shownA = current;
  $("compare").addEventListener("change", (e) => {
    // A snapshot needs A's image: before it loaded there is nothing to hold.
    choose(e.target.value === SNAPSHOT && !shownA() ? null : e.target.value);
  });
  $("split").addEventListener("input", () => redraw());
  choose(null);
  offerComparisons(null, []);
}
