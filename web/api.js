// The farm's HTTP API: requests with the token, errors with the server's message.
// Paths are relative so the page also works behind a path prefix.

export const API = "api/v1";

let token = ""; // the API token the user typed; every request sends it

export function setToken(value) {
  token = value.trim();
}

export class ApiError extends Error {
  constructor(status, detail) {
    super(`HTTP ${status}: ${formatDetail(detail)}`);
    this.status = status;
  }
}

function formatDetail(detail) {
  if (typeof detail === "string") return detail;
  if (Array.isArray(detail)) {
    // Validation errors: [{loc: ["body", "stop", "spp"], msg}, ...]
    return detail
      .map((d) => {
        const loc = (d.loc ?? []).filter((part, i) => i > 0 || part !== "body").join(".");
        return loc ? `${loc}: ${d.msg}` : d.msg;
      })
      .join("; ");
  }
  return JSON.stringify(detail);
}

export async function errorDetail(res) {
  const text = await res.text();
  try {
    return JSON.parse(text).detail ?? text;
  } catch {
    return text || res.statusText;
  }
}

export function authHeaders(headers = {}) {
  return token ? { ...headers, Authorization: `Bearer ${token}` } : headers;
}

export async function api(path, { method = "GET", json, body } = {}) {
  const headers = authHeaders(json === undefined ? {} : { "Content-Type": "application/json" });
  if (json !== undefined) body = JSON.stringify(json);
  const res = await fetch(`${API}${path}`, { method, headers, body });
  if (!res.ok) throw new ApiError(res.status, await errorDetail(res));
  return res.status === 204 ? null : res.json();
}

export const jobPath = (id) => `/jobs/${encodeURIComponent(id)}`;
export const jobUrl = (id, rest) => `${API}${jobPath(id)}/${rest}`;

// Images come through fetch() as well: an <img src> or a link cannot send the Authorization
// header, which a farm that keeps its reads private (FIIRAY_PUBLIC_READ=false) requires.
export async function fetchFile(url) {
  const res = await fetch(url, { headers: authHeaders(), cache: "no-store" });
  if (!res.ok) throw new ApiError(res.status, await errorDetail(res));
  return res;
}

// The merged image (or, with `denoised`, the denoised one) as linear float32 RGB (image.f32:
// raw little-endian, size in headers).
export async function fetchFloatImage(jobId, version, denoised = false) {
  const res = await fetchFile(jobUrl(jobId, `image.f32?v=${version}${denoised ? "&denoised=true" : ""}`));
  const width = Number(res.headers.get("X-Image-Width"));
  const height = Number(res.headers.get("X-Image-Height"));
  const bytes = await res.arrayBuffer();
  if (bytes.byteLength !== width * height * 12) throw new Error("image.f32: size does not match its headers");
  // Every browser this page runs in is little-endian, as the format is: no byte swapping.
  return { width, height, rgb: new Float32Array(bytes) };
}

// The name the server gives a download (Content-Disposition's filename*, else filename).
export function fileNameOf(res, fallback) {
  const header = res.headers.get("Content-Disposition") ?? "";
  const exact = /filename\*=UTF-8''([^;]+)/i.exec(header);
  if (exact) return decodeURIComponent(exact[1]);
  return /filename="([^"]+)"/i.exec(header)?.[1] ?? fallback;
}
