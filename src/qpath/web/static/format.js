// Numbers, durations, costs and dates as the page shows them.

export function formatInt(n) {
  return typeof n === "number" ? n.toLocaleString("en-US") : "–";
}
export function formatSeconds(s) {
  if (typeof s !== "number") return "–";
  if (s < 1) return `${(s * 1000).toFixed(s < 0.01 ? 2 : 0)} ms`;
  if (s < 120) return `${s.toFixed(2)} s`;
  return `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`;
}
export function formatCost(c) {
  return typeof c === "number" ? (Number.isInteger(c) ? String(c) : c.toFixed(3)) : "–";
}
export function formatDate(seconds) {
  const d = new Date(seconds * 1000);
  const pad = (n) => String(n).padStart(2, "0");
  return `${d.getFullYear()}-${pad(d.getMonth() + 1)}-${pad(d.getDate())} ${pad(d.getHours())}:${pad(d.getMinutes())}`;
}
export function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (ch) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[ch]);
}
