// How numbers, durations and stop rules read in the viewer.

export function fmtDuration(s) {
  if (s == null) return "—";
  if (s < 60) return `${s.toFixed(s < 10 ? 1 : 0)} s`;
  const m = Math.floor(s / 60);
  if (m < 60) return `${m} min ${String(Math.floor(s % 60)).padStart(2, "0")} s`;
  return `${Math.floor(m / 60)} h ${String(m % 60).padStart(2, "0")} min`;
}

export const fmtPercent = (x) => (x == null ? "—" : `${(x * 100).toFixed(x < 0.1 ? 2 : 1)} %`);
const fmtNumber = (x) => (Number.isInteger(x) ? String(x) : x.toFixed(1));
export const plural = (n, word) => `${n.toLocaleString()} ${word}${n === 1 ? "" : "s"}`;

export function fmtUnits(x, unit) {
  const [scale, prefix] = x >= 1e9 ? [1e9, "G"] : x >= 1e6 ? [1e6, "M"] : x >= 1e3 ? [1e3, "k"] : [1, ""];
  return `${(x / scale).toFixed(scale === 1 ? 0 : 1)} ${prefix}${unit}`;
}

export const fmtChange = (x) => (x == null ? "—" : x.toPrecision(2));

// "3 firefly pixels (brightest at 12,40)": fireflies are pixels resting on one or two samples.
export function fmtFireflies(report) {
  if (!report) return "—";
  const at = report.worst.map((f) => `${f.x},${f.y}`).join(" ");
  return `${plural(report.pixels, "firefly pixel")}${at ? ` (brightest at ${at})` : ""}`;
}

export const fmtSamples = (job) => `${fmtNumber(job.samples_done)} / ${job.settings.spp ?? "?"} spp`;

export const STOP_FORMATS = {
  spp: (v) => `${v} spp`,
  time_limit: fmtDuration,
  target_error: (v) => `err ${fmtPercent(v)}`,
  denoised_change: (v) => `denoised change ${v}`,
};

// Why an ended job ended, and what it reached: "time limit 30 s reached at 12.5 spp".
export function fmtStopReason(job) {
  const reason = job.stop_reason;
  if (!reason) return null;
  const at = `at ${fmtNumber(job.samples_done)} spp`;
  if (reason === "spp") return `${fmtNumber(job.samples_done)} spp reached`;
  if (reason === "time_limit") return `time limit ${fmtDuration(job.stop.time_limit)} reached ${at}`;
  if (reason === "target_error") return `target error ${fmtPercent(job.stop.target_error)} reached ${at}`;
  if (reason === "denoised_change") {
    return `denoised image changed ${fmtChange(job.denoised_change)} < ${job.stop.denoised_change} ${at}`;
  }
  return `${reason} ${at}`;
}
