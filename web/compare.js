// A/B comparison: the selected job (A) left of a split, another job of the same size (B) right
// of it, tone-mapped alike. This module owns B and the split.

import { fetchFloatImage } from "./api.js";
import { $, el, showError } from "./dom.js";

const b = { job: null, version: 0, rgb: null, busy: false };
let jobA = null;
let choices = []; // the jobs B may be
let offered = null; // the choices the select holds: rebuilt only when they change (it may be open)
let redraw = () => {};

const sizeOf = (job) => `${job.settings.width}×${job.settings.height}`;

function choose(id) {
  Object.assign(b, { job: id || null, version: 0, rgb: null });
  $("compare").value = id ?? "";
  delete $("compare").dataset.shown;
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
    $("compare").dataset.shown = `${job.id}@${job.image_version}`;
    redraw();
  } catch (err) {
    showError("Loading the image to compare failed", err);
    choose(null);
  } finally {
    b.busy = false;
  }
}

// Offers the jobs with an image of A's size; called whenever the jobs or the selection change.
export function offerComparisons(selected, jobs) {
  if (selected?.id !== jobA?.id && b.job) choose(null);
  jobA = selected;
  choices = selected
    ? jobs.filter((j) => j.id !== selected.id && j.image_version > 0 && sizeOf(j) === sizeOf(selected))
    : [];
  const key = choices.map((j) => `${j.id} ${j.name}`).join("\n");
  const select = $("compare");
  if (key !== offered) {
    offered = key;
    select.replaceChildren(
      el("option", { value: "", textContent: "Compare: off" }),
      ...choices.map((j) => el("option", { value: j.id, textContent: `B: ${j.name || j.id}` })),
    );
    select.value = b.job ?? "";
  }
  select.disabled = choices.length === 0;
  const jobB = choices.find((j) => j.id === b.job);
  if (b.job && !jobB) choose(null); // deleted, or A changed size
  else if (jobB) loadB(jobB);
}

// What the canvas shows right of the split, or null: {rgb, split} with split in [0, 1].
export function comparison() {
  return b.rgb ? { rgb: b.rgb, split: Number($("split").value) } : null;
}

export function setupCompare(onChange) {
  redraw = onChange;
  $("compare").addEventListener("change", (e) => choose(e.target.value));
  $("split").addEventListener("input", () => redraw());
  choose(null);
  offerComparisons(null, []);
}
