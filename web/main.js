// fiiRay farm viewer: ES modules, no framework, no build step. This one wires them together
// and polls the farm.

import { setToken } from "./api.js";
import { loadViews } from "./colour.js";
import { offerComparisons } from "./compare.js";
import { $, setText, setupBanner, showError } from "./dom.js";
import { plural } from "./format.js";
import { addJob, allJobs, onJobsChange, refreshJobs, selectedJob, setupJobs, watchJob } from "./jobs.js";
import { retryImage, setupPreview, showJob } from "./preview.js";
import { loadScenes, setupScenes } from "./scenes.js";
import { setupJobForm } from "./submit.js";
import { liveWorkers, refreshWorkers } from "./workers.js";

const POLL_MS = 2000;
const TOKEN_KEY = "fiiray.token";

function renderSummary() {
  const count = (st) => allJobs().filter((j) => j.state === st).length;
  const workers = plural(liveWorkers(), "worker");
  setText($("summary"), `${count("running")} running · ${count("queued")} queued · ${workers}`);
}

function setConnection(ok) {
  $("conn").classList.toggle("bad", !ok);
  $("conn").title = ok ? "Connected" : "API unreachable or refusing";
}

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
      setConnection(pollErrors === 0);
    }
    setTimeout(tick, POLL_MS);
  };
  tick();
}

function setupToken() {
  const input = $("token");
  input.value = localStorage.getItem(TOKEN_KEY) ?? "";
  setToken(input.value);
  input.addEventListener("input", () => {
    setToken(input.value);
    localStorage.setItem(TOKEN_KEY, input.value.trim());
  });
  // Reads may need the token too (when the farm is not public): reread, and restart the stream.
  input.addEventListener("change", () => {
    loadScenes().catch((err) => showError("Loading scenes failed", err));
    loadViews().catch((err) => showError("Loading the display views failed", err));
    watchJob(selectedJob()?.id);
    retryImage();
  });
}

function start() {
  setupBanner();
  setupToken();
  setupScenes();
  setupJobForm(addJob);
  setupJobs();
  setupPreview();
  onJobsChange(() => {
    showJob(selectedJob());
    offerComparisons(selectedJob(), allJobs());
    renderSummary();
  });
  loadScenes().catch((err) => showError("Loading scenes failed", err));
  loadViews().catch((err) => showError("Loading the display views failed", err));
  poll(refreshJobs, "Loading jobs failed");
  poll(async () => {
    await refreshWorkers();
    renderSummary();
  }, "Loading workers failed");
  showJob(null);
}

start();
