// The selected job's image: fetched once per image version as linear float32 and tone-mapped
// here (exposure, gamma and the view cost no request: a view's LUT comes once), shown on a canvas
// that zooms, fits and pans, with the tiles in flight drawn over it, a probe of the linear values
// under the cursor, and B (another job, or this one earlier) right of a split when comparing.

import { fetchFile, fetchFloatImage, fileNameOf, jobUrl } from "./api.js";
import { chosenView, isStandard, lutFor, lutSpan } from "./colour.js";
import { comparison, setupCompare } from "./compare.js";
import { $, setText, showError } from "./dom.js";

const SVG = "http://www.w3.org/2000/svg";
const LUT_SIZE = 1 << 16; // tone curve steps over [0, 1]: finer than 8 bits even where sRGB is steep
const ZOOM_STEP = 2;
const MIN_SCALE = 1 / 64;
const MAX_SCALE = 64;

// What the canvas shows; a denoised image's version is the image_version it was made from.
const image = { job: null, version: 0, denoised: false, width: 0, height: 0, rgb: null };
const load = { busy: false, failed: "" }; // one fetch at a time; a version that failed, not again
const view = { fit: true, scale: 1, x: 0, y: 0 }; // canvas pixels -> stage: scale, then offset
let wanted = null; // the job the page shows; its newest version is what load fetches next
let drag = null;

// ---------------------------------------------------------------- tone mapping

// Gamma replaces the sRGB curve of the standard view; other views and looks have their own.
function tone() {
  const choice = chosenView();
  const srgb = $("gamma-srgb").getAttribute("aria-pressed") === "true" || !isStandard(choice);
  return { exposure: Number($("exposure").value), gamma: srgb ? null : Number($("gamma").value), ...choice };
}

// Display value (0-255) of every clamped linear value, as the server's PNGs encode it (the
// sRGB curve or x^(1/gamma)); exposure scales before the lookup.
function toneCurve(gamma) {
  const lut = new Uint8ClampedArray(LUT_SIZE);
  for (let i = 0; i < LUT_SIZE; i++) {
    const x = i / (LUT_SIZE - 1);
    const encoded = gamma ? x ** (1 / gamma) : x <= 0.0031308 ? 12.92 * x : 1.055 * x ** (1 / 2.4) - 0.055;
    lut[i] = Math.round(encoded * 255);
  }
  return lut;
}

// Tone-maps pixels [from, to) of linear `rgb` into RGBA `px`.
function toneSpan(rgb, px, from, to, lut, k) {
  for (let i = from * 3, o = from * 4; i < to * 3; i += 3, o += 4) {
    for (let c = 0; c < 3; c++) {
      const x = rgb[i + c] * k;
      // NaN fails both tests and is black; +inf is white, as on the server.
      px[o + c] = lut[x >= 1 ? LUT_SIZE - 1 : x > 0 ? Math.round(x * (LUT_SIZE - 1)) : 0];
    }
    px[o + 3] = 255;
  }
}

// The column where B starts: the width when not comparing.
function splitColumn() {
  const compared = comparison();
  return compared ? Math.round(compared.split * image.width) : image.width;
}

// The function that tone-maps a span of pixels for the chosen view: null while its LUT loads
// (draw is called again when it came).
function spanFunction(choice, gamma) {
  if (isStandard(choice)) {
    const curve = toneCurve(gamma);
    return (rgb, px, from, to, k) => toneSpan(rgb, px, from, to, curve, k);
  }
  const lut = lutFor(choice, draw, (err) => showError(`Loading the ${choice.view} view failed`, err));
  return lut && ((rgb, px, from, to, k) => lutSpan(rgb, px, from, to, lut, k));
}

function draw() {
  if (!image.rgb) return;
  const { exposure, gamma, view, look } = tone();
  const span = spanFunction({ view, look }, gamma);
  if (!span) return;
  const k = 2 ** exposure;
  const canvas = $("preview");
  const ctx = canvas.getContext("2d");
  const out = ctx.createImageData(image.width, image.height);
  const { width, height } = image;
  const split = splitColumn();
  for (let y = 0; y < height; y++) {
    span(image.rgb, out.data, y * width, y * width + split, k);
    if (split < width) span(comparison().rgb, out.data, y * width + split, (y + 1) * width, k);
  }
  ctx.putImageData(out, 0, 0);
  canvas.dataset.view = `${view}|${look}`; // what the canvas shows, for whoever waits on it
  const line = $("split-line");
  line.hidden = split === width;
  line.style.left = `${(100 * split) / width}%`;
}

function onToneChange() {
  const { exposure, gamma, view, look } = tone();
  const standard = isStandard({ view, look });
  setText($("exposure-value"), exposure.toFixed(1));
  setText($("gamma-value"), gamma ? gamma.toFixed(2) : standard ? "sRGB" : view);
  $("gamma").classList.toggle("inactive", !gamma);
  $("gamma").disabled = !standard;
  $("gamma-srgb").disabled = !standard;
  draw();
  updateDownloads();
}

// ---------------------------------------------------------------- loading

// The denoised image is shown when the toggle is on and the job was submitted with denoise.
function showsDenoised(job) {
  return Boolean(job?.denoise) && $("denoised-toggle").getAttribute("aria-pressed") === "true";
}

// The version of the image `job` should show: null while the denoiser has none yet.
function wantedVersion(job) {
  return showsDenoised(job) ? job.denoised_version : job.image_version;
}

async function loadWanted() {
  const job = wanted;
  if (load.busy || !job) return;
  const denoised = showsDenoised(job);
  const version = wantedVersion(job);
  if (version == null || version < 1) return; // version 0: nothing merged yet
  if (image.job === job.id && image.denoised === denoised && image.version >= version) return;
  const key = `${job.id}@${version}${denoised ? " denoised" : ""}`;
  if (key === load.failed) return;
  load.busy = true;
  try {
    const loaded = await fetchFloatImage(job.id, version, denoised);
    if (wanted?.id !== job.id || showsDenoised(wanted) !== denoised) return;
    const newJob = image.job !== job.id || image.width !== loaded.width || image.height !== loaded.height;
    Object.assign(image, { job: job.id, version, denoised }, loaded);
    const canvas = $("preview");
    if (newJob) {
      canvas.width = loaded.width;
      canvas.height = loaded.height;
      $("tiles").setAttribute("viewBox", `0 0 ${loaded.width} ${loaded.height}`);
      view.fit = true;
    }
    draw();
    canvas.dataset.job = job.id;
    canvas.dataset.version = String(version);
    canvas.dataset.denoised = String(denoised);
    $("frame").hidden = false;
    place();
    drawTiles();
  } catch (err) {
    load.failed = key;
    showError("Loading the image failed", err);
  } finally {
    load.busy = false;
    loadWanted(); // a newer version may have come meanwhile: one request for a burst of them
  }
}

// The page shows `job` (or nothing): called whenever the job or the selection changes.
export function showJob(job) {
  const switched = job?.id !== wanted?.id;
  wanted = job ?? null;
  if (switched) {
    $("frame").hidden = true;
    image.rgb = null;
    image.job = null;
    showProbe(null);
  }
  $("denoised-toggle").disabled = !job?.denoise;
  let waiting = "Loading…";
  if (!(job?.image_version > 0)) waiting = "Waiting for the first samples…";
  else if (wantedVersion(job) == null) waiting = "Waiting for the denoiser…";
  setText($("placeholder"), job ? waiting : "Select a job to see its image");
  drawTiles();
  updateDownloads();
  loadWanted();
}

// Refused without the token, maybe: try the image again once the token changes.
export function retryImage() {
  load.failed = "";
  loadWanted();
}

// ---------------------------------------------------------------- tiles in flight

function drawTiles() {
  const svg = $("tiles");
  const tiles = image.job && wanted?.id === image.job ? wanted.tiles_in_flight : [];
  svg.replaceChildren(
    ...tiles.map(({ rect: [x0, y0, x1, y1], worker }) => {
      const r = document.createElementNS(SVG, "rect");
      const attributes = { x: x0, y: y0, width: x1 - x0, height: y1 - y0 };
      for (const [k, v] of Object.entries(attributes)) r.setAttribute(k, v);
      r.classList.add("tile");
      r.classList.toggle("claimed", worker != null);
      const title = document.createElementNS(SVG, "title");
      title.textContent = worker ? `rendering on ${worker}` : "queued";
      r.append(title);
      return r;
    }),
  );
}

// ---------------------------------------------------------------- zoom, fit and pan

function fitScale() {
  const stage = $("stage");
  return Math.min(stage.clientWidth / image.width, stage.clientHeight / image.height);
}

// Lays the frame out from the view; a fitted view is recomputed from the stage's size.
function place() {
  if (!image.width) return;
  const stage = $("stage");
  if (view.fit) {
    view.scale = fitScale();
    view.x = (stage.clientWidth - image.width * view.scale) / 2;
    view.y = (stage.clientHeight - image.height * view.scale) / 2;
  }
  const frame = $("frame");
  frame.style.width = `${image.width * view.scale}px`;
  frame.style.height = `${image.height * view.scale}px`;
  frame.style.transform = `translate(${view.x}px, ${view.y}px)`;
  // Percent of the image's own pixels, as on screen (devicePixelRatio screen pixels a CSS px).
  setText($("zoom-value"), `${Math.round(view.scale * devicePixelRatio * 100)} %`);
  $("zoom-fit").setAttribute("aria-pressed", String(view.fit));
}

// Zoom to `scale` keeping the image point under stage point (px, py) where it is.
function zoomTo(scale, px, py) {
  const s = Math.min(MAX_SCALE, Math.max(MIN_SCALE, scale));
  view.x = px - (px - view.x) * (s / view.scale);
  view.y = py - (py - view.y) * (s / view.scale);
  view.scale = s;
  view.fit = false;
  place();
}

const stageCentre = () => [$("stage").clientWidth / 2, $("stage").clientHeight / 2];

function stagePoint(event) {
  const r = $("stage").getBoundingClientRect();
  return [event.clientX - r.left, event.clientY - r.top];
}

// ---------------------------------------------------------------- probe

function showProbe(pixel) {
  const probe = $("probe");
  if (!pixel) {
    setText(probe, "Point at the image for its linear RGB");
    delete probe.dataset.x;
    return;
  }
  const [x, y] = pixel;
  const split = splitColumn();
  const source = x < split ? image.rgb : comparison().rgb;
  const side = split === image.width ? "" : x < split ? "A " : "B ";
  const i = (y * image.width + x) * 3;
  const rgb = [...source.subarray(i, i + 3)];
  probe.dataset.x = String(x);
  probe.dataset.y = String(y);
  const values = ["R", "G", "B"].map((c, k) => `${c} ${rgb[k].toPrecision(4)}`).join("  ");
  setText(probe, `${side}x ${x}, y ${y}: ${values}`);
}

function probeAt(event) {
  if (!image.rgb || $("frame").hidden) return;
  const [px, py] = stagePoint(event);
  const x = Math.floor((px - view.x) / view.scale);
  const y = Math.floor((py - view.y) / view.scale);
  showProbe(x >= 0 && y >= 0 && x < image.width && y < image.height ? [x, y] : null);
}

// ---------------------------------------------------------------- downloads

function updateDownloads() {
  const job = wanted;
  const ready = job && wantedVersion(job) > 0;
  const { exposure, gamma, view, look } = tone();
  const params = new URLSearchParams({ exposure: String(exposure) });
  if (gamma) params.set("gamma", String(gamma));
  if (!isStandard({ view, look })) {
    params.set("view", view);
    params.set("look", look);
  }
  const denoised = showsDenoised(job);
  if (denoised) params.set("denoised", "true");
  const links = {
    "download-png": ready && jobUrl(job.id, `image.png?${params}`),
    "download-exr": ready && jobUrl(job.id, denoised ? "image.exr?denoised=true" : "image.exr"),
  };
  for (const [id, href] of Object.entries(links)) {
    const a = $(id);
    a.classList.toggle("disabled", !href);
    a.setAttribute("aria-disabled", String(!href));
    if (href) a.href = href;
    else a.removeAttribute("href");
  }
}

// A click on PNG or EXR: fetched with the token, then saved from a blob: URL under the name
// the server gives it (the job's). The link keeps the API URL, to copy or open on a public farm.
async function downloadImage(event) {
  const link = event.currentTarget;
  event.preventDefault();
  if (!link.href) return; // disabled: no image yet
  const fallback = `image.${link.id.slice(-3)}`;
  try {
    const res = await fetchFile(link.href);
    const objectUrl = URL.createObjectURL(await res.blob());
    const save = document.createElement("a");
    save.href = objectUrl;
    save.download = fileNameOf(res, fallback);
    save.click();
    // The download has started reading the blob once click() returned; freeing it at once
    // could still cut it short in some browsers, so a little later.
    setTimeout(() => URL.revokeObjectURL(objectUrl), 60_000);
  } catch (err) {
    showError(`Downloading the ${fallback.slice(-3).toUpperCase()} failed`, err);
  }
}

// ---------------------------------------------------------------- wiring

function flip(toggle) {
  toggle.setAttribute("aria-pressed", String(toggle.getAttribute("aria-pressed") !== "true"));
}

export function setupPreview() {
  setupCompare(draw, () => (image.rgb ? image : null));
  const stage = $("stage");
  new ResizeObserver(place).observe(stage);
  stage.addEventListener(
    "wheel",
    (e) => {
      if (!image.rgb) return;
      e.preventDefault();
      zoomTo(view.scale * 2 ** (-e.deltaY / 300), ...stagePoint(e));
    },
    { passive: false },
  );
  stage.addEventListener("pointerdown", (e) => {
    if (!image.rgb || e.button !== 0) return;
    drag = { x: e.clientX - view.x, y: e.clientY - view.y };
    stage.setPointerCapture(e.pointerId);
  });
  stage.addEventListener("pointermove", (e) => {
    const [x, y] = drag ? [e.clientX - drag.x, e.clientY - drag.y] : [view.x, view.y];
    if (x !== view.x || y !== view.y) {
      Object.assign(view, { fit: false, x, y });
      place();
    }
    probeAt(e);
  });
  for (const end of ["pointerup", "pointercancel"]) stage.addEventListener(end, () => (drag = null));
  stage.addEventListener("pointerleave", () => showProbe(null));
  $("zoom-fit").addEventListener("click", () => {
    view.fit = true;
    place();
  });
  $("zoom-1").addEventListener("click", () => zoomTo(1 / devicePixelRatio, ...stageCentre()));
  $("zoom-in").addEventListener("click", () => zoomTo(view.scale * ZOOM_STEP, ...stageCentre()));
  $("zoom-out").addEventListener("click", () => zoomTo(view.scale / ZOOM_STEP, ...stageCentre()));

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
    flip(e.currentTarget);
    onToneChange();
  });
  $("view").addEventListener("change", onToneChange);
  $("look").addEventListener("change", onToneChange);
  $("denoised-toggle").addEventListener("click", (e) => {
    flip(e.currentTarget);
    updateDownloads();
    loadWanted();
  });
  onToneChange();
  showProbe(null);
}
