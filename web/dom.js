// Small DOM helpers and the error banner.

export const $ = (id) => document.getElementById(id);

export function el(tag, props = {}, ...children) {
  const node = Object.assign(document.createElement(tag), props);
  node.append(...children);
  return node;
}

export function setText(node, text) {
  if (node.textContent !== text) node.textContent = text;
}

// Keyed update: rows are reused so clicks, focus and hover survive the 2 s refresh.
export function syncList(container, items, key, create, update) {
  const existing = new Map([...container.children].map((row) => [row.dataset.key, row]));
  items.forEach((item, i) => {
    const k = key(item);
    let row = existing.get(k);
    if (!row) {
      row = create(item);
      row.dataset.key = k;
    }
    existing.delete(k);
    update(row, item);
    if (container.children[i] !== row) container.insertBefore(row, container.children[i] ?? null);
  });
  for (const row of existing.values()) row.remove();
}

let bannerTimer;
export function showError(context, err) {
  const banner = $("error-banner");
  banner.querySelector(".banner-text").textContent = `${context} — ${err.message}`;
  banner.hidden = false;
  clearTimeout(bannerTimer);
  bannerTimer = setTimeout(() => (banner.hidden = true), 15000);
}

export function setupBanner() {
  document.querySelector("#error-banner .banner-close").addEventListener("click", () => {
    $("error-banner").hidden = true;
  });
}
