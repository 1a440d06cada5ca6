// The new-job form: empty fields are left out so the scene's (or the API's) defaults apply.

import { api } from "./api.js";
import { $, showError } from "./dom.js";

function numberField(id) {
  const value = $(id).valueAsNumber;
  return Number.isFinite(value) ? value : undefined;
}

function jobRequest() {
  const seed = $("seed").value.trim();
  const integrator = $("integrator").value;
  return {
    scene_id: $("scene-select").value,
    name: $("name").value.trim() || undefined,
    width: numberField("width"),
    height: numberField("height"),
    integrator: integrator || undefined,
    max_depth: numberField("max-depth"),
    // Seeds go up to 2**64, past a double's exact integers: send the digits as they are typed.
    seed: seed ? (JSON.rawJSON?.(BigInt(seed).toString()) ?? Number(seed)) : undefined,
    pssmlt: integrator === "pssmlt" ? { integrator: $("pssmlt-integrator").value } : undefined,
    denoise: $("denoise").checked || undefined,
    mode: $("mode").value || undefined,
    tile_size: numberField("tile-size"),
    samples_per_chunk: numberField("samples-per-chunk"),
    stop: {
      spp: numberField("spp"),
      time_limit: numberField("time-limit"),
      target_error: numberField("target-error"),
      denoised_change: numberField("denoised-change"),
    },
    priority: numberField("priority"),
  };
}

// onSubmitted(job): the job the farm created.
export function setupJobForm(onSubmitted) {
  $("mode").addEventListener("change", () => {
    $("samples-per-chunk").placeholder = $("mode").value === "progressive" ? "4" : "16"; // the API's defaults
  });
  $("job-form").addEventListener("submit", async (event) => {
    event.preventDefault();
    const button = $("submit-button");
    button.disabled = true;
    try {
      onSubmitted(await api("/jobs", { method: "POST", json: jobRequest() }));
    } catch (err) {
      showError("Submit failed", err);
    } finally {
      button.disabled = false;
    }
  });
}
