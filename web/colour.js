// Display views and looks (GET colour/views), and each view baked into a 3D LUT on a log2 shaper
// (GET colour/views/{view}/lut), fetched once per view and look and applied here, so exposure
// costs no request whatever the view. The standard view without a look is the exact sRGB curve
// preview.js applies itself.

import { API, fetchFile } from "./api.js";
import { $, el } from "./dom.js";

export const STANDARD = { view: "standard", look: "none" };
const luts = new Map(); // "view|look" -> LUT, or the promise of one while it loads

// Fills the view and look selects from the farm's list (the page starts with standard / none),
// keeping what is chosen if the farm still offers it.
export async function loadViews() {
  const { views, looks, default_view: view, default_look: look } = await (
    await fetchFile(`${API}/colour/views`)
  ).json();
  for (const [id, items, chosen] of [
    ["view", views, view],
    ["look", looks, look],
  ]) {
    const select = $(id);
    const before = select.value;
    select.replaceChildren(...items.map((v) => el("option", { value: v.name, title: v.description }, v.name)));
    select.value = items.some((v) => v.name === before) ? before : chosen;
  }
}

export function chosenView() {
  return { view: $("view").value || STANDARD.view, look: $("look").value || STANDARD.look };
}

export const isStandard = ({ view, look }) => view === STANDARD.view && look === STANDARD.look;

async function fetchLut(view, look) {
  const url = `${API}/colour/views/${encodeURIComponent(view)}/lut?look=${encodeURIComponent(look)}`;
  const res = await fetchFile(url);
  const number = (name) => Number(res.headers.get(`X-Lut-${name}`));
  const size = number("Size");
  const table = new Float32Array(await res.arrayBuffer());
  if (table.length !== size ** 3 * 3) throw new Error(`${view} LUT: size does not match its headers`);
  return { size, log2Min: number("Log2-Min"), log2Max: number("Log2-Max"), midGrey: number("Mid-Grey"), table };
}

// The LUT of `choice` if it is here; else null, fetching it and calling `ready` once it came.
export function lutFor({ view, look }, ready, failed) {
  const key = `${view}|${look}`;
  const known = luts.get(key);
  if (known && !(known instanceof Promise)) return known;
  if (!known) {
    const loading = fetchLut(view, look).then(
      (lut) => {
        luts.set(key, lut);
        ready();
      },
      (err) => {
        luts.delete(key);
        failed(err);
      },
    );
    luts.set(key, loading);
  }
  return null;
}

const logs = new WeakMap(); // linear image -> its log2, made once: exposure is then a shift

function log2Image(rgb) {
  let log2 = logs.get(rgb);
  if (!log2) {
    log2 = new Float32Array(rgb.length);
    for (let i = 0; i < rgb.length; i++) log2[i] = Math.log2(rgb[i]); // 0: -inf, < 0 and NaN: NaN
    logs.set(rgb, log2);
  }
  return log2;
}

// Lattice coordinate in [0, n - 1] of a channel whose log2 (exposure included) is `stops`:
// NaN and values at or below the lowest lattice point take the first one, +inf the last.
function coordinate(stops, perStop, top) {
  const u = stops * perStop;
  return u > 0 ? (u > top ? top : u) : 0;
}

// Display values of pixels [from, to) of linear `rgb`, scaled by k, into RGBA `px`: each channel
// through the log2 shaper to a lattice coordinate, then trilinear interpolation.
export function lutSpan(rgb, px, from, to, lut, k) {
  const { size: n, table } = lut;
  const log2 = log2Image(rgb);
  const perStop = (n - 1) / (lut.log2Max - lut.log2Min);
  const shift = Math.log2(k) - Math.log2(lut.midGrey) - lut.log2Min; // stops above the first point
  const top = n - 1;
  const sg = n * 3;
  const sb = n * n * 3;
  for (let i = from * 3, o = from * 4; i < to * 3; i += 3, o += 4) {
    const ur = coordinate(log2[i] + shift, perStop, top);
    const ug = coordinate(log2[i + 1] + shift, perStop, top);
    const ub = coordinate(log2[i + 2] + shift, perStop, top);
    const ir = ur >= top ? top - 1 : ur | 0;
    const ig = ug >= top ? top - 1 : ug | 0;
    const ib = ub >= top ? top - 1 : ub | 0;
    const fr = ur - ir;
    const fg = ug - ig;
    const fb = ub - ib;
    const base = ib * sb + ig * sg + ir * 3;
    for (let c = 0; c < 3; c++) {
      const p = base + c;
      const c00 = table[p] + (table[p + 3] - table[p]) * fr;
      const c10 = table[p + sg] + (table[p + sg + 3] - table[p + sg]) * fr;
      const c01 = table[p + sb] + (table[p + sb + 3] - table[p + sb]) * fr;
      const c11 = table[p + sb + sg] + (table[p + sb + sg + 3] - table[p + sb + sg]) * fr;
      const c0 = c00 + (c10 - c00) * fg;
      const c1 = c01 + (c11 - c01) * fg;
      px[o + c] = (c0 + (c1 - c0) * fb) * 255;
    }
    px[o + 3] = 255;
  }
}
