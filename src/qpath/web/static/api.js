// The JSON API (documented at /docs) and the notice line that reports what went wrong.
import { $ } from "./model.js";

// `method` `url` with the JSON `body`; the answer's JSON, or an Error with the server's message
// (`error.status`, `error.data`: the HTTP status and the answer).
export async function api(method, url, body) {
  const options = { method, headers: { Accept: "application/json" } };
  if (body !== undefined) {
    options.headers["Content-Type"] = "application/json";
    options.body = JSON.stringify(body);
  }
  const response = await fetch(url, options);
  const text = await response.text();
  let data = null;
  if (text) {
    try { data = JSON.parse(text); } catch { data = { detail: text }; }
  }
  if (!response.ok) {
    const error = new Error(errorText(response.status, data));
    error.status = response.status;
    error.data = data;
    throw error;
  }
  return data;
}

function errorText(status, data) {
  if (data && typeof data.message === "string") return data.message;
  if (data && typeof data.detail === "string") return data.detail;
  return `request failed (HTTP ${status})`;
}

export function notify(text, kind = "info", seconds = 6) {
  const box = $("notice");
  box.textContent = text;
  box.className = "notice" + (kind === "error" ? " error" : "");
  box.hidden = false;
  clearTimeout(notify.timer);
  if (seconds) notify.timer = setTimeout(() => { box.hidden = true; }, seconds * 1000);
}
