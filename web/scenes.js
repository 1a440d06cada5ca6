// The scene card: uploads, the scene list, and the scene's settings as the form's placeholders.

import { api } from "./api.js";
import { $, el, showError } from "./dom.js";
import { fmtUnits, plural } from "./format.js";

let scenes = new Map(); // id -> scene, the ones the select offers

// A folder zipped twice is two bundles (the archive's timestamps differ), so two scenes of the
// same name: the list offers the newest of each name, where it would show identical entries.
function newestOfEachName(list) {
  const seen = new Set();
  return list
    .sort((a, b) => b.uploaded_at - a.uploaded_at)
    .filter((s) => {
      const name = `${s.filename}\n${s.scene_file}`;
      return !seen.has(name) && seen.add(name);
    });
}

export async function loadScenes(selectId) {
  const shown = newestOfEachName(await api("/scenes"));
  scenes = new Map(shown.map((s) => [s.id, s]));
  const select = $("scene-select");
  const keep = selectId ?? select.value;
  select.replaceChildren(
    ...(shown.length
      ? shown.map((s) => el("option", { value: s.id, textContent: `${s.filename} · ${s.scene_file}` }))
      : [el("option", { value: "", textContent: "No scenes yet" })]),
  );
  if (scenes.has(keep)) select.value = keep;
  showSceneDefaults();
}

// The scene's own settings become the placeholders of the fields left empty to use them.
function showSceneDefaults() {
  const scene = scenes.get($("scene-select").value);
  const s = scene?.info?.settings ?? {};
  const placeholders = { width: s.width, height: s.height, "max-depth": s.max_depth, seed: s.seed, spp: s.spp };
  for (const [id, value] of Object.entries(placeholders)) $(id).placeholder = value ?? "";
  $("integrator-default").textContent = s.integrator ? `scene default (${s.integrator})` : "scene default";
  $("name").placeholder = scene ? scene.scene_file.split("/").pop().replace(/\.xml$/i, "") : "";
  const info = scene?.info ?? {};
  $("scene-info").textContent = scene
    ? [
        s.width && `${s.width}×${s.height}`,
        s.spp && `${s.spp} spp`,
        info.triangles != null && plural(info.triangles, "triangle"),
        info.lights != null && plural(info.lights, "light") + lightKinds(info.light_types),
        fmtUnits(scene.size_bytes, "B"),
      ]
        .filter(Boolean)
        .join(" · ")
    : "";
}

// " (1 image, 3 spot)": what kinds of light a scene holds.
function lightKinds(types) {
  const kinds = Object.entries(types ?? {}).map(([kind, n]) => `${n} ${kind}`);
  return kinds.length ? ` (${kinds.join(", ")})` : "";
}

async function uploadScene() {
  const input = $("scene-file");
  const file = input.files[0];
  if (!file) {
    showError("Upload", new Error("choose a scene file first"));
    return;
  }
  const button = $("upload-button");
  button.disabled = true;
  $("upload-status").textContent = `Uploading ${file.name}…`;
  try {
    const form = new FormData();
    form.append("file", file);
    const scene = await api("/scenes", { method: "POST", body: form });
    await loadScenes(scene.id);
    $("upload-status").textContent = `Uploaded ${scene.filename} (${fmtUnits(scene.size_bytes, "B")})`;
    input.value = "";
  } catch (err) {
    $("upload-status").textContent = "Upload failed";
    showError("Upload failed", err);
  } finally {
    button.disabled = false;
  }
}

export function setupScenes() {
  $("upload-button").addEventListener("click", uploadScene);
  $("scene-select").addEventListener("change", showSceneDefaults);
}
