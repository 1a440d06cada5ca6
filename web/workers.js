// The workers card. This module owns the list of workers.

import { api } from "./api.js";
import { $, el, setText, syncList } from "./dom.js";
import { fmtUnits } from "./format.js";
import { getJob } from "./jobs.js";

const ORDER = { rendering: 0, idle: 1, gone: 2 };
let workers = [];

export const liveWorkers = () => workers.filter((w) => w.state !== "gone").length;

function createRow() {
  return el(
    "div",
    { className: "worker-row" },
    el("span", { className: "worker-name" }),
    el("span", { className: "worker-state badge" }),
    el("span", { className: "worker-meta" }),
  );
}

function updateRow(row, w) {
  row.dataset.state = w.state;
  setText(row.querySelector(".worker-name"), w.id);
  setText(row.querySelector(".worker-state"), w.state);
  const parts = [w.host, `${w.cores} cores / ${w.threads} threads`];
  if (w.state === "rendering" && w.current_job) parts.push(`on ${getJob(w.current_job)?.name || w.current_job}`);
  if (w.samples_per_second > 0 && w.state !== "gone") parts.push(fmtUnits(w.samples_per_second, "samples/s"));
  setText(row.querySelector(".worker-meta"), parts.join(" · "));
}

export async function refreshWorkers() {
  workers = (await api("/workers")).sort((a, b) => ORDER[a.state] - ORDER[b.state] || a.id.localeCompare(b.id));
  syncList($("workers"), workers, (w) => w.id, createRow, updateRow);
  setText($("worker-count"), String(liveWorkers()));
}
