// qpath page: the grid editor, live trainings, saved maps and runs.
// No build step, no libraries: everything talks to the JSON API documented at /docs.
"use strict";

const COLORS = {
  free: [244, 244, 239],
  blocked: [45, 45, 52],
  grid: "rgba(120, 120, 110, 0.28)",
  node: "rgba(90, 90, 85, 0.75)",
  nodeOnBlocked: "rgba(210, 210, 205, 0.8)",
  learned: "#1a9641",
  optimal: "#e66101",
  live: "#52b27a",
  demo: "#5e3c99",
  start: "#2f6fd0",
  goal: "#d7301f",
};
const ACTIVE = new Set(["queued", "running"]);

const $ = (id) => document.getElementById(id);

const state = {
  info: null,
  height: 10,
  width: 10,
  blocked: new Uint8Array(100),
  start: [9, 0],
  goal: [0, 9],
  mapId: null,
  mapName: "",
  tool: "obstacle",
  cell: 40,
  overlay: { learned: null, optimal: null, live: null },
  demo: [],
  runId: null,
  run: null,
  source: null,
  stroke: null,
  runsTimer: null,
};

// --- the API ------------------------------------------------------------------------------------
async function api(method, url, body) {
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

function notify(text, kind = "info", seconds = 6) {
  const box = $("notice");
  box.textContent = text;
  box.className = "notice" + (kind === "error" ? " error" : "");
  box.hidden = false;
  clearTimeout(notify.timer);
  if (seconds) notify.timer = setTimeout(() => { box.hidden = true; }, seconds * 1000);
}

// --- the map model ------------------------------------------------------------------------------
const index = (r, c) => r * state.width + c;
const same = (a, b) => a && b && a[0] === b[0] && a[1] === b[1];

function rows() {
  const out = [];
  for (let r = 0; r < state.height; r++) {
    let line = "";
    for (let c = 0; c < state.width; c++) line += state.blocked[index(r, c)] ? "#" : ".";
    out.push(line);
  }
  return out;
}

function setMap(height, width, blocked, start, goal) {
  state.height = height;
  state.width = width;
  state.blocked = blocked;
  state.start = start;
  state.goal = goal;
  $("rows").value = height;
  $("cols").value = width;
  clearOverlay();
  rebuildBase();
  layout();
}

function loadRows(mapRows, start, goal) {
  const height = mapRows.length;
  const width = mapRows[0].length;
  const blocked = new Uint8Array(height * width);
  let s = start || null;
  let g = goal || null;
  mapRows.forEach((line, r) => {
    for (let c = 0; c < width; c++) {
      const ch = line[c];
      if (ch === "#" || ch === "@") blocked[r * width + c] = 1;
      else if (ch === "S" && !s) s = [r, c];
      else if (ch === "G" && !g) g = [r, c];
    }
  });
  state.demo = [];
  showDemoMessage(null);
  setMap(height, width, blocked, s, g);
  updateDemoStatus();
}

function resize(height, width) {
  const blocked = new Uint8Array(height * width);
  for (let r = 0; r < Math.min(height, state.height); r++) {
    for (let c = 0; c < Math.min(width, state.width); c++) {
      blocked[r * width + c] = state.blocked[index(r, c)];
    }
  }
  const clamp = (cell) => (cell && cell[0] < height && cell[1] < width ? cell : null);
  const start = clamp(state.start) || [height - 1, 0];
  const goal = clamp(state.goal) || [0, width - 1];
  if (!same(start, state.start) || !same(goal, state.goal)) {
    clearDemo("Resizing moved the start or the goal: the demonstration was cleared.");
  }
  blocked[start[0] * width + start[1]] = 0;
  blocked[goal[0] * width + goal[1]] = 0;
  setMap(height, width, blocked, start, goal);
  mapEdited();
}

function mapEdited() {
  if (state.overlay.learned || state.overlay.optimal) clearOverlay();
  checkDemo();
  updateTitle();
}

function clearOverlay() {
  state.overlay = { learned: null, optimal: null, live: null };
  draw();
}

function updateTitle() {
  const name = state.mapName || "Untitled map";
  $("stage-title").textContent = `${name} — ${state.height} × ${state.width}`;
}

// --- drawing the map ----------------------------------------------------------------------------
const canvas = $("map");
const ctx = canvas.getContext("2d");
const base = document.createElement("canvas");
let baseImage = null;

function rebuildBase() {
  base.width = state.width;
  base.height = state.height;
  const bctx = base.getContext("2d");
  baseImage = bctx.createImageData(state.width, state.height);
  for (let i = 0; i < state.blocked.length; i++) paintPixel(i);
  bctx.putImageData(baseImage, 0, 0);
}

function paintPixel(i) {
  const color = state.blocked[i] ? COLORS.blocked : COLORS.free;
  const p = i * 4;
  baseImage.data[p] = color[0];
  baseImage.data[p + 1] = color[1];
  baseImage.data[p + 2] = color[2];
  baseImage.data[p + 3] = 255;
}

function layout() {
  const wrap = $("canvas-wrap");
  const available = Math.max(200, wrap.clientWidth - 10);
  const tall = Math.max(320, window.innerHeight - 190);
  const cell = Math.max(1, Math.min(48, available / state.width, tall / state.height));
  state.cell = cell >= 1 ? Math.floor(cell) : cell;  // whole pixels per cell: crisp walls
  const cssWidth = Math.round(state.cell * state.width);
  const cssHeight = Math.round(state.cell * state.height);
  const ratio = window.devicePixelRatio || 1;
  canvas.style.width = cssWidth + "px";
  canvas.style.height = cssHeight + "px";
  canvas.width = Math.round(cssWidth * ratio);
  canvas.height = Math.round(cssHeight * ratio);
  updateTitle();
  draw();
}

let drawPending = false;
function draw() {
  if (drawPending) return;
  drawPending = true;
  requestAnimationFrame(() => {
    drawPending = false;
    drawNow();
  });
}

function drawNow() {
  const ratio = canvas.width / (state.cell * state.width);
  const cell = state.cell;
  const width = state.width * cell;
  const height = state.height * cell;
  ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
  ctx.imageSmoothingEnabled = cell < 1;
  ctx.clearRect(0, 0, width, height);
  if (baseImage) {
    base.getContext("2d").putImageData(baseImage, 0, 0);
    ctx.drawImage(base, 0, 0, width, height);
  }
  if (cell >= 6) {
    ctx.strokeStyle = COLORS.grid;
    ctx.lineWidth = 1 / ratio;
    ctx.beginPath();
    for (let c = 1; c < state.width; c++) { ctx.moveTo(c * cell, 0); ctx.lineTo(c * cell, height); }
    for (let r = 1; r < state.height; r++) { ctx.moveTo(0, r * cell); ctx.lineTo(width, r * cell); }
    ctx.stroke();
  }
  if ($("node-numbers").checked && cell >= 20) drawNodeNumbers(cell);
  if (cell >= 6) {
    const thick = Math.max(2, Math.min(7, cell * 0.16));
    if (state.overlay.optimal) drawPath(state.overlay.optimal, COLORS.optimal, thick * 1.7, [thick * 2.2, thick * 1.6]);
    if (state.demo.length) drawDemo(thick);
    if (state.overlay.live) drawPath(state.overlay.live, COLORS.live, thick * 0.9, [thick * 0.6, thick * 1.2]);
    if (state.overlay.learned) drawPath(state.overlay.learned, COLORS.learned, thick * 1.1, []);
  } else {  // big maps: thin solid lines, the optimal one wider beneath
    const thin = Math.max(1.2, cell * 0.55);
    if (state.overlay.optimal) drawPath(state.overlay.optimal, COLORS.optimal, thin * 1.8, []);
    if (state.demo.length) drawPath(state.demo, COLORS.demo, thin, []);
    if (state.overlay.live) drawPath(state.overlay.live, COLORS.live, thin, []);
    if (state.overlay.learned) drawPath(state.overlay.learned, COLORS.learned, thin, []);
  }
  if (state.start) drawMarker(state.start, COLORS.start, "S");
  if (state.goal) drawMarker(state.goal, COLORS.goal, "G");
}

function drawNodeNumbers(cell) {
  ctx.font = `${Math.max(8, Math.min(12, cell * 0.27))}px system-ui, sans-serif`;
  ctx.textAlign = "left";
  ctx.textBaseline = "top";
  for (let r = 0; r < state.height; r++) {
    for (let c = 0; c < state.width; c++) {
      ctx.fillStyle = state.blocked[index(r, c)] ? COLORS.nodeOnBlocked : COLORS.node;
      ctx.fillText(String(index(r, c)), c * cell + 2, r * cell + 2);
    }
  }
}

function drawPath(path, color, lineWidth, dash) {
  if (!path || path.length === 0) return;
  const cell = state.cell;
  ctx.save();
  ctx.strokeStyle = color;
  ctx.lineWidth = lineWidth;
  ctx.lineJoin = "round";
  ctx.lineCap = "round";
  ctx.setLineDash(dash);
  ctx.beginPath();
  path.forEach(([r, c], i) => {
    const x = (c + 0.5) * cell;
    const y = (r + 0.5) * cell;
    if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
  });
  ctx.stroke();
  ctx.restore();
}

function drawDemo(thick) {
  // dashed, with a dot on every demonstrated cell (wider than the learned line drawn over it)
  drawPath(state.demo, COLORS.demo, thick, [thick * 1.5, thick * 1.2]);
  const cell = state.cell;
  ctx.save();
  ctx.fillStyle = COLORS.demo;
  for (const [r, c] of state.demo) {
    ctx.beginPath();
    ctx.arc((c + 0.5) * cell, (r + 0.5) * cell, thick * 0.85, 0, Math.PI * 2);
    ctx.fill();
  }
  ctx.restore();
}

function drawMarker([r, c], color, letter) {
  const cell = state.cell;
  const radius = Math.max(5, cell * 0.36);
  const x = (c + 0.5) * cell;
  const y = (r + 0.5) * cell;
  ctx.save();
  ctx.fillStyle = color;
  ctx.strokeStyle = "#fff";
  ctx.lineWidth = Math.max(1, radius * 0.18);
  ctx.beginPath();
  ctx.arc(x, y, radius, 0, Math.PI * 2);
  ctx.fill();
  ctx.stroke();
  if (radius >= 8) {
    ctx.fillStyle = "#fff";
    ctx.font = `bold ${Math.round(radius * 1.1)}px system-ui, sans-serif`;
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    ctx.fillText(letter, x, y + 0.5);
  }
  ctx.restore();
}

// --- editing with the pointer -------------------------------------------------------------------
function cellAt(event) {
  const rect = canvas.getBoundingClientRect();
  const c = Math.floor(((event.clientX - rect.left) / rect.width) * state.width);
  const r = Math.floor(((event.clientY - rect.top) / rect.height) * state.height);
  if (r < 0 || c < 0 || r >= state.height || c >= state.width) return null;
  return [r, c];
}

function setCell(r, c, value) {
  if (value && (same([r, c], state.start) || same([r, c], state.goal))) return false;
  const i = index(r, c);
  if (state.blocked[i] === value) return false;
  state.blocked[i] = value;
  paintPixel(i);
  return true;
}

function lineCells(from, to) {
  // Bresenham: the cells from `from` to `to`, each a neighbour of the one before, so a fast
  // drag leaves no gaps.
  let [r0, c0] = from;
  const [r1, c1] = to;
  const dr = Math.abs(r1 - r0);
  const dc = Math.abs(c1 - c0);
  const sr = r0 < r1 ? 1 : -1;
  const sc = c0 < c1 ? 1 : -1;
  let err = dc - dr;
  const cells = [];
  for (;;) {
    cells.push([r0, c0]);
    if (r0 === r1 && c0 === c1) break;
    const e2 = 2 * err;
    if (e2 > -dr) { err -= dr; c0 += sc; }
    if (e2 < dc) { err += dc; r0 += sr; }
  }
  return cells;
}

function paintLine(from, to, value) {
  let changed = false;
  for (const [r, c] of lineCells(from, to)) changed = setCell(r, c, value) || changed;
  return changed;
}

function placeEndpoint(which, cell) {
  const other = which === "start" ? state.goal : state.start;
  if (same(cell, other)) {
    notify(`The ${which} cannot be on the ${which === "start" ? "goal" : "start"}.`, "error", 3);
    return;
  }
  state.blocked[index(cell[0], cell[1])] = 0;
  paintPixel(index(cell[0], cell[1]));
  if (!same(cell, state[which])) clearDemo(`Moving the ${which} cleared the demonstration.`);
  state[which] = cell;
  mapEdited();
  draw();
}

canvas.addEventListener("pointerdown", (event) => {
  const cell = cellAt(event);
  if (!cell) return;
  event.preventDefault();
  canvas.setPointerCapture(event.pointerId);
  if (state.tool === "start" || state.tool === "goal") {
    placeEndpoint(state.tool, cell);
    return;
  }
  if (state.tool === "demo") {
    if (event.button === 0) startDemoStroke(cell);
    return;
  }
  const erase = state.tool === "erase" || event.button === 2 || state.blocked[index(cell[0], cell[1])] === 1;
  state.stroke = { value: erase ? 0 : 1, last: cell, changed: false };
  state.stroke.changed = setCell(cell[0], cell[1], state.stroke.value);
  draw();
});

canvas.addEventListener("pointermove", (event) => {
  const cell = cellAt(event);
  showHover(cell);
  if (!state.stroke || !cell) return;
  if (same(cell, state.stroke.last)) return;
  if (state.stroke.demo) {
    demoStrokeTo(cell);
    return;
  }
  state.stroke.changed = paintLine(state.stroke.last, cell, state.stroke.value) || state.stroke.changed;
  state.stroke.last = cell;
  draw();
});

function endStroke() {
  if (state.stroke && state.stroke.changed) mapEdited();
  state.stroke = null;
}
canvas.addEventListener("pointerup", endStroke);
canvas.addEventListener("pointercancel", endStroke);
canvas.addEventListener("pointerleave", () => showHover(null));
canvas.addEventListener("contextmenu", (event) => event.preventDefault());

function showHover(cell) {
  $("hover").textContent = cell
    ? `row ${cell[0]}, col ${cell[1]} · node ${index(cell[0], cell[1])}${state.blocked[index(cell[0], cell[1])] ? " · obstacle" : ""}`
    : "";
}

// --- the demonstration: a path from the start to the goal shown to the learner -------------------
// The checks mirror the API's (qpath.learn.demo), in its words, so a bad step is explained at
// once; the server checks the demonstration again when the training is posted.
const cellText = ([r, c]) => `(${r},${c})`;
const blockedAt = ([r, c]) => state.blocked[index(r, c)] === 1;
const demoComplete = () => state.demo.length > 0 && same(state.demo[state.demo.length - 1], state.goal);

function stepProblem(from, to) {
  const dr = to[0] - from[0];
  const dc = to[1] - from[1];
  if (Math.max(Math.abs(dr), Math.abs(dc)) !== 1) return "the cells are not neighbours";
  if (blockedAt(to)) return `${cellText(to)} is blocked`;
  if (dr !== 0 && dc !== 0 && !$("corner_cutting").checked) {
    for (const side of [[from[0], to[1]], [to[0], from[1]]]) {
      if (blockedAt(side)) return `it cuts the corner of blocked ${cellText(side)} (corner cutting is off)`;
    }
  }
  return null;
}

function extendDemo(cell) {
  // Add `cell` to the demonstration (stepping back onto the cell before undoes the last step);
  // return why it cannot be added, or null.
  const demo = state.demo;
  if (demo.length === 0) {
    if (same(cell, state.start)) { demo.push(cell); return null; }
    return `A demonstration begins at the start ${cellText(state.start)}: press there and drag to the goal.`;
  }
  const last = demo[demo.length - 1];
  if (same(cell, last)) return null;
  if (demo.length >= 2 && same(cell, demo[demo.length - 2])) { demo.pop(); return null; }
  if (same(last, state.goal)) return "The demonstration already ends at the goal: step back along it, or clear it.";
  const why = stepProblem(last, cell);
  if (why) return `Step ${demo.length} ${cellText(last)} → ${cellText(cell)} is not a legal move: ${why}.`;
  demo.push(cell);
  return null;
}

function startDemoStroke(cell) {
  // pressing on the demonstration cuts it back to that cell; elsewhere it is the next step
  const at = state.demo.findLastIndex((c) => same(c, cell));
  let problem = null;
  if (at >= 0) state.demo.length = at + 1;
  else problem = extendDemo(cell);
  state.stroke = { demo: true, last: cell };
  showDemoMessage(problem);
  demoChanged();
}

function demoStrokeTo(cell) {
  let problem = null;
  for (const step of lineCells(state.stroke.last, cell).slice(1)) {
    problem = extendDemo(step);
    if (problem) break;
  }
  state.stroke.last = cell;
  // keep the first reason a drag stopped (an obstacle), not the "not neighbours" that follow
  if (!problem || $("demo-message").hidden) showDemoMessage(problem);
  demoChanged();
}

function demoProblem() {
  // why the demonstration no longer fits the map, or null
  const demo = state.demo;
  if (!same(demo[0], state.start)) return "it does not begin at the start.";
  for (let k = 0; k < demo.length; k++) {
    const [r, c] = demo[k];
    if (r >= state.height || c >= state.width) return `${cellText(demo[k])} is outside the map.`;
    if (blockedAt(demo[k])) return `${cellText(demo[k])} on it is now an obstacle.`;
    const why = k > 0 && stepProblem(demo[k - 1], demo[k]);
    if (why) return `step ${k} ${cellText(demo[k - 1])} → ${cellText(demo[k])} is no longer a legal move: ${why}.`;
  }
  return null;
}

function checkDemo() {
  const problem = state.demo.length ? demoProblem() : null;
  if (problem) clearDemo(`The demonstration was cleared: ${problem}`);
}

function clearDemo(message) {
  if (state.demo.length === 0) return;
  state.demo = [];
  showDemoMessage(message);
  demoChanged();
}

function showDemoMessage(text) {
  const box = $("demo-message");
  box.textContent = text || "";
  box.hidden = !text;
}

function demoChanged() {
  updateDemoStatus();
  draw();
}

function updateDemoStatus() {
  const moves = state.demo.length - 1;
  $("clear-demo").disabled = state.demo.length === 0;
  let text = "No demonstration.";
  if (state.demo.length) {
    text = `Demonstration: ${moves} move${moves === 1 ? "" : "s"}` +
      (demoComplete() ? ", start to goal; it goes with the next training." : " so far; go on to the goal.");
    const learner = currentLearner();
    if (learner && !learner.q_settings) text += ` ${learner.name} starts with its moves known and explores no further than its cost.`;
  }
  $("demo-status").textContent = text;
}

$("clear-demo").addEventListener("click", () => clearDemo(null));

canvas.addEventListener("keydown", (event) => {
  if (state.tool !== "demo" || !state.demo.length) return;
  if (event.key === "Backspace" || event.key === "Delete") {
    event.preventDefault();
    state.demo.pop();
    showDemoMessage(null);
    demoChanged();
  }
});

$("corner_cutting").addEventListener("change", checkDemo);

// --- map tools ----------------------------------------------------------------------------------
const TOOL_HINTS = {
  obstacle: "Click or drag to paint obstacles (a stroke that starts on an obstacle erases; right button erases).",
  erase: "Click or drag to erase obstacles.",
  start: "Click a free cell to place the start.",
  goal: "Click a free cell to place the goal.",
  demo: "Press on the start and drag through neighbouring cells to the goal: the learner is shown " +
    "this path. Step back along it to undo, press on it to cut it there; Backspace removes the last cell.",
};

function chooseTool(tool) {
  state.tool = tool;
  $("tool-hint").textContent = TOOL_HINTS[tool];
}

document.querySelectorAll('input[name="tool"]').forEach((input) => {
  input.addEventListener("change", () => chooseTool(input.value));
});
chooseTool(state.tool);

$("resize").addEventListener("click", () => {
  const max = state.info ? state.info.max_side : 512;
  const height = parseInt($("rows").value, 10);
  const width = parseInt($("cols").value, 10);
  if (!(height >= 2 && height <= max && width >= 2 && width <= max)) {
    notify(`Rows and columns must be between 2 and ${max}.`, "error");
    return;
  }
  resize(height, width);
});

$("clear").addEventListener("click", () => {
  state.blocked.fill(0);
  rebuildBase();
  mapEdited();
  draw();
});

$("node-numbers").addEventListener("change", draw);

$("generate").addEventListener("click", async () => {
  const body = {
    kind: $("gen-kind").value,
    height: parseInt($("rows").value, 10),
    width: parseInt($("cols").value, 10),
  };
  const density = $("gen-density").value;
  if (body.kind === "random" && density !== "") body.density = Number(density);
  const seed = $("gen-seed").value;
  if (seed !== "") body.seed = parseInt(seed, 10);
  try {
    const data = await api("POST", "/api/maps/generate", body);
    state.mapId = null;
    state.mapName = `${body.kind} ${data.height}×${data.width}`;
    $("map-name").value = state.mapName;
    loadRows(data.map, data.start, data.goal);
  } catch (error) {
    notify(error.message, "error");
  }
});

$("upload").addEventListener("change", async (event) => {
  const file = event.target.files[0];
  event.target.value = "";
  if (!file) return;
  if (file.size > 16 * 1024 * 1024) {
    notify(`${file.name} is too large (${Math.round(file.size / 1048576)} MiB).`, "error");
    return;
  }
  try {
    const text = await file.text();
    const data = await api("POST", "/api/maps/parse", { text, filename: file.name });
    state.mapId = null;
    state.mapName = file.name.replace(/\.[^.]*$/, "");
    $("map-name").value = state.mapName;
    loadRows(data.map, data.start, data.goal);
    if (!state.start) state.start = firstFree(0, 1);
    if (!state.goal) state.goal = firstFree(state.blocked.length - 1, -1);
    draw();
    notify(data.note || `Loaded ${file.name} (${data.height} × ${data.width}).`, "info", data.note ? 10 : 4);
  } catch (error) {
    notify(error.message, "error", 10);
  }
});

function firstFree(from, step) {
  for (let i = from; i >= 0 && i < state.blocked.length; i += step) {
    if (!state.blocked[i] && !same([Math.floor(i / state.width), i % state.width], state.start)) {
      return [Math.floor(i / state.width), i % state.width];
    }
  }
  return null;
}

function downloadText(text, filename) {
  const url = URL.createObjectURL(new Blob([text], { type: "text/plain" }));
  const a = document.createElement("a");
  a.href = url;
  a.download = filename;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

function fileStem() {
  return (state.mapName || "map").replace(/[^A-Za-z0-9._-]+/g, "-").slice(0, 60) || "map";
}

$("download-ascii").addEventListener("click", () => {
  const lines = rows().map((line, r) => line.split("").map((ch, c) => {
    if (same([r, c], state.start)) return "S";
    if (same([r, c], state.goal)) return "G";
    return ch;
  }).join(""));
  downloadText(lines.join("\n") + "\n", `${fileStem()}.txt`);
});

$("download-movingai").addEventListener("click", () => {
  const body = rows().map((line) => line.replaceAll("#", "@")).join("\n");
  downloadText(`type octile\nheight ${state.height}\nwidth ${state.width}\nmap\n${body}\n`, `${fileStem()}.map`);
});

$("save-map").addEventListener("click", async () => {
  const name = $("map-name").value.trim() || undefined;
  try {
    const saved = await api("POST", "/api/maps", { name, map: rows(), start: state.start, goal: state.goal });
    state.mapId = saved.id;
    state.mapName = saved.name;
    updateTitle();
    notify(`Saved map #${saved.id} “${saved.name}”.`, "info", 3);
    refreshMaps();
  } catch (error) {
    notify(error.message, "error");
  }
});

// --- the training form --------------------------------------------------------------------------
const NUMBER_FIELDS = ["alpha", "gamma", "temperature", "epsilon", "seed", "max_episodes", "time_limit"];
const INTEGER_FIELDS = new Set(["seed", "max_episodes"]);

function currentLearner() {
  return (state.info && state.info.learners.find((l) => l.name === $("learner").value)) || null;
}

function updateForm() {
  const learner = currentLearner();
  const takesQ = !learner || learner.q_settings;
  document.querySelectorAll(".q-only").forEach((el) => {
    el.classList.toggle("disabled", !takesQ);
    el.querySelectorAll("input, select").forEach((input) => { input.disabled = !takesQ; });
  });
  if (learner) {
    $("learner-summary").textContent = learner.summary;
    for (const option of $("exploration").options) {
      option.disabled = option.value !== "" && !learner.explorations.includes(option.value);
    }
    if ($("exploration").selectedOptions[0].disabled) $("exploration").value = "";
    const d = learner.defaults;
    $("alpha").placeholder = d.alpha ?? "";
    $("gamma").placeholder = d.gamma ?? "";
    $("max_episodes").placeholder = d.max_episodes ?? "default";
  }
  const exploration = $("exploration").value || (learner && learner.defaults.exploration) || "boltzmann";
  const boltzmann = takesQ && exploration === "boltzmann";
  const epsilon = takesQ && exploration === "epsilon";
  document.querySelectorAll(".boltzmann-only").forEach((el) => { el.hidden = !boltzmann; });
  document.querySelectorAll(".epsilon-only").forEach((el) => { el.hidden = !epsilon; });
}

$("learner").addEventListener("change", () => { updateForm(); updateDemoStatus(); });
$("exploration").addEventListener("change", updateForm);

function trainingBody() {
  const body = {
    name: state.mapName ? `${state.mapName}` : undefined,
    map: rows(),
    start: state.start,
    goal: state.goal,
    learner: $("learner").value,
    metric: $("metric").value,
    corner_cutting: $("corner_cutting").checked,
  };
  if (state.mapId) body.map_id = state.mapId;
  if (state.demo.length) body.demos = [state.demo];
  for (const name of ["exploration", "init"]) {
    const el = $(name);
    if (!el.disabled && el.value) body[name] = el.value;
  }
  for (const name of NUMBER_FIELDS) {
    const el = $(name);
    if (el.disabled || el.closest("[hidden]") || el.value === "") continue;
    body[name] = INTEGER_FIELDS.has(name) ? parseInt(el.value, 10) : Number(el.value);
  }
  return body;
}

function showFormError(error) {
  document.querySelectorAll(".invalid").forEach((el) => el.classList.remove("invalid"));
  const box = $("form-error");
  if (!error) { box.hidden = true; return; }
  box.textContent = error.message;
  box.hidden = false;
  const detail = error.data && Array.isArray(error.data.detail) ? error.data.detail : [];
  for (const item of detail) {
    const field = item.loc && item.loc[1];
    const el = field && $(field);
    if (el && el.tagName !== "CANVAS") el.classList.add("invalid");
    if (field === "demos") showDemoMessage(error.message);
  }
}

$("train-form").addEventListener("submit", async (event) => {
  event.preventDefault();
  showFormError(null);
  if (!state.start || !state.goal) {
    showFormError(new Error("Place the start and the goal first."));
    return;
  }
  if (state.demo.length && !demoComplete()) {
    showFormError(new Error("The demonstration does not reach the goal yet: draw it on to the goal, or clear it."));
    return;
  }
  $("train").disabled = true;
  try {
    const created = await api("POST", "/api/runs", trainingBody());
    state.runId = created.id;
    history.replaceState(null, "", `#run=${created.id}`);
    clearOverlay();
    resetRunCard(created.id, created.status);
    watch(created.id);
    refreshRuns();
  } catch (error) {
    showFormError(error);
  } finally {
    $("train").disabled = false;
  }
});

$("cancel").addEventListener("click", async () => {
  if (!state.runId) return;
  $("cancel").disabled = true;
  try {
    const run = await api("POST", `/api/runs/${state.runId}/cancel`);
    showRun(run);
  } catch (error) {
    notify(error.message, "error");
  }
  refreshRuns();
});

// --- watching a run -----------------------------------------------------------------------------
function watch(runId) {
  if (state.source) state.source.close();
  const source = new EventSource(`/api/runs/${runId}/events`);
  state.source = source;
  source.addEventListener("progress", (event) => {
    if (state.runId !== runId) return;
    showProgress(JSON.parse(event.data));
  });
  source.addEventListener("end", (event) => {
    source.close();
    if (state.source === source) state.source = null;
    if (state.runId !== runId) return;
    const run = JSON.parse(event.data);
    if (run.deleted) { resetRunCard(null); return; }
    showRun(run);
    refreshRuns();
  });
}

function resetRunCard(runId, status) {
  $("run-id").textContent = runId ? `#${runId}` : "";
  setStatus(status || "no run");
  for (const id of ["stat-episodes", "stat-steps", "stat-time", "stat-cost", "stat-optimal", "stat-stop"]) {
    $(id).textContent = "–";
  }
  $("verdict").hidden = true;
  $("path-nodes").hidden = true;
  $("run-demos").hidden = true;
  $("run-error").hidden = true;
  $("downloads").innerHTML = '<li class="muted">Finish a run to download its files.</li>';
  $("cancel").disabled = !ACTIVE.has(status);
  charts.clear();
}

function setStatus(status) {
  const badge = $("run-status");
  badge.textContent = status;
  badge.className = "badge " + status.replace(/\s+/g, "-");
}

function showProgress(data) {
  setStatus(data.status + (data.status === "queued" && data.queue_position ? ` (${data.queue_position} ahead)` : ""));
  $("cancel").disabled = !ACTIVE.has(data.status);
  const p = data.progress || {};
  $("stat-episodes").textContent = formatInt(p.episodes);
  $("stat-steps").textContent = formatInt(p.env_steps);
  $("stat-time").textContent = formatSeconds(p.seconds);
  if (data.curve) charts.show(data.curve);
  if (data.path) {
    state.overlay.live = data.path;
    draw();
  }
}

function showRun(run) {
  state.run = run;
  $("run-id").textContent = `#${run.id}`;
  setStatus(run.status);
  $("cancel").disabled = !ACTIVE.has(run.status);
  const p = run.progress || {};
  $("stat-episodes").textContent = formatInt(p.episodes);
  $("stat-steps").textContent = formatInt(p.env_steps);
  $("stat-time").textContent = formatSeconds(p.seconds);
  $("run-error").hidden = !run.error || run.status === "done";
  $("run-error").textContent = run.error || "";
  showRunDemos(run);
  const result = run.result;
  if (result) {
    $("stat-episodes").textContent = formatInt(result.episodes);
    $("stat-steps").textContent = formatInt(result.env_steps);
    $("stat-time").textContent = formatSeconds(result.train_seconds);
    $("stat-cost").textContent = result.cost === null ? "goal not reached" : formatCost(result.cost);
    $("stat-optimal").textContent = formatCost(result.optimal_cost);
    $("stat-stop").textContent = result.stop_reason.replaceAll("_", " ");
    const verdict = $("verdict");
    verdict.hidden = false;
    if (result.optimal) {
      verdict.className = "verdict good";
      verdict.textContent = "✓ The learned path is optimal.";
    } else if (result.cost !== null) {
      verdict.className = "verdict bad";
      verdict.textContent = `The learned path is ${((result.cost_ratio - 1) * 100).toFixed(1)}% longer than the optimum.`;
    } else {
      verdict.className = "verdict bad";
      verdict.textContent = "The greedy path does not reach the goal yet.";
    }
    const nodes = result.nodes;
    $("path-nodes").hidden = nodes.length === 0;
    $("path-nodes").textContent = "Path (nodes): " + (nodes.length > 40
      ? nodes.slice(0, 20).join(" → ") + " → … → " + nodes.slice(-5).join(" → ")
      : nodes.join(" → "));
    state.overlay = { learned: result.path, optimal: result.optimal_path, live: null };
    draw();
    loadCurve(run.id);
  } else if (!ACTIVE.has(run.status)) {
    state.overlay.live = null;
    draw();
  }
  showDownloads(run);
}

function showRunDemos(run) {
  // what the run was shown: from the result when done (moves, cost against the optimum)
  const demos = run.demos || [];
  const box = $("run-demos");
  box.hidden = demos.length === 0;
  if (!demos.length) return;
  const result = run.result;
  const metric = (run.settings && run.settings.metric) || "octile";
  const lines = demos.map((cells, i) => {
    const name = demos.length > 1 ? `Demonstration ${i + 1}` : "Demonstration";
    const summary = result && result.demos && result.demos[i];
    if (!summary) return `${name}: ${cells.length - 1} moves.`;
    const cost = summary[`cost_${metric}`];
    const above = result.optimal_cost > 0 ? (cost / result.optimal_cost - 1) * 100 : 0;
    const versus = above > 1e-7 ? `${above.toFixed(1)}% above the optimum` : "optimal";
    return `${name}: ${summary.steps} moves, cost ${formatCost(cost)} (${versus}).`;
  });
  box.textContent = lines.join(" ");
}

async function loadCurve(runId) {
  try {
    const curve = await api("GET", `/api/runs/${runId}/curve?max_points=1500`);
    if (state.runId === runId) charts.show(curve);
  } catch {
    charts.clear();
  }
}

function showDownloads(run) {
  const list = $("downloads");
  list.innerHTML = "";
  const items = run.downloads || [];
  if (items.length === 0) {
    list.innerHTML = '<li class="muted">Finish a run to download its files.</li>';
    return;
  }
  const names = { map: "Map", policy: "Policy", figures: "Figures", robot: "Robot" };
  let group = null;
  for (const item of items) {
    if (item.group !== group) {
      group = item.group;
      const head = document.createElement("li");
      head.className = "group";
      head.textContent = names[group] || group;
      list.appendChild(head);
    }
    const li = document.createElement("li");
    const a = document.createElement("a");
    a.href = item.href;
    a.textContent = item.label;
    a.setAttribute("download", "");
    li.appendChild(a);
    list.appendChild(li);
  }
}

async function openRun(runId) {
  try {
    const run = await api("GET", `/api/runs/${runId}`);
    state.runId = run.id;
    history.replaceState(null, "", `#run=${run.id}`);
    state.mapId = run.map_id;
    state.mapName = run.name;
    $("map-name").value = run.name;
    loadRows(run.map, run.start, run.goal);
    applySettings(run.settings);
    const demos = run.demos || [];
    state.demo = demos.length ? demos[0].map(([r, c]) => [r, c]) : [];
    if (demos.length > 1) notify(`Run #${run.id} was shown ${demos.length} demonstrations; the map shows the first.`, "info");
    demoChanged();
    resetRunCard(run.id, run.status);
    showRun(run);
    if (ACTIVE.has(run.status)) watch(run.id);
    markCurrent();
  } catch (error) {
    notify(error.message, "error");
  }
}

function applySettings(settings) {
  if (!settings) return;
  if (settings.learner) $("learner").value = settings.learner;
  $("metric").value = settings.metric || "octile";
  $("corner_cutting").checked = !!settings.corner_cutting;
  $("exploration").value = settings.exploration || "";
  $("init").value = settings.init || "";
  for (const name of NUMBER_FIELDS) {
    const value = settings[name];
    $(name).value = typeof value === "number" ? value : (Array.isArray(value) ? value[0] : "");
  }
  if (settings.seed === undefined || settings.seed === null) $("seed").value = 0;
  updateForm();
}

// --- the reward charts (figs. 7 and 8 of the paper: per episode and over time) -------------------
const charts = {
  curve: null,
  show(curve) {
    this.curve = curve;
    this.draw();
  },
  clear() {
    this.curve = null;
    this.draw();
  },
  draw() {
    const c = this.curve;
    drawChart($("chart-episodes"), c, "episodes", "episode", "Return per episode");
    drawChart($("chart-time"), c, "seconds", "time (s)", "Return over time");
  },
};

function drawChart(element, curve, xKey, xLabel, title) {
  const ratio = window.devicePixelRatio || 1;
  const cssWidth = element.clientWidth || 320;
  const cssHeight = element.clientHeight || 170;
  element.width = Math.round(cssWidth * ratio);
  element.height = Math.round(cssHeight * ratio);
  const g = element.getContext("2d");
  g.setTransform(ratio, 0, 0, ratio, 0, 0);
  g.clearRect(0, 0, cssWidth, cssHeight);
  g.font = "11px system-ui, sans-serif";
  g.fillStyle = "#1f2328";
  g.textBaseline = "top";
  g.textAlign = "left";
  g.fillText(title + (curve && curve.binned ? ` (${curve.episodes.length} bins)` : ""), 4, 2);
  const left = 46, right = 10, top = 20, bottom = 28;
  const plotW = cssWidth - left - right;
  const plotH = cssHeight - top - bottom;
  if (!curve || curve.episodes.length === 0) {
    g.fillStyle = "#68707a";
    g.textAlign = "center";
    g.fillText("no episodes yet", left + plotW / 2, top + plotH / 2 - 6);
    return;
  }
  const xs = curve[xKey];
  const ys = curve.returns;
  const lows = curve.low || ys;
  const highs = curve.high || ys;
  // episodes from 0; time from the end of the first episode (the first chunk may be slow)
  let xMin = xKey === "episodes" ? 0 : Math.min(...xs);
  let xMax = Math.max(...xs);
  if (!(xMax > xMin)) xMax = xMin + 1;
  let yMin = Math.min(...lows);
  let yMax = Math.max(...highs);
  if (!(yMax > yMin)) { yMin -= 1; yMax += 1; }
  const pad = (yMax - yMin) * 0.05;
  yMin -= pad; yMax += pad;
  const X = (x) => left + ((x - xMin) / (xMax - xMin)) * plotW;
  const Y = (y) => top + (1 - (y - yMin) / (yMax - yMin)) * plotH;

  // axes and ticks
  g.strokeStyle = "#d8dce1";
  g.lineWidth = 1;
  g.fillStyle = "#68707a";
  g.textAlign = "right";
  g.textBaseline = "middle";
  const yTicks = ticks(yMin, yMax, 4);
  for (const t of yTicks) {
    g.beginPath(); g.moveTo(left, Y(t)); g.lineTo(left + plotW, Y(t)); g.stroke();
    g.fillText(formatTick(t, yTicks.step), left - 4, Y(t));
  }
  g.textAlign = "center";
  g.textBaseline = "top";
  const xTicks = ticks(xMin, xMax, 5);
  for (const t of xTicks) {
    g.beginPath(); g.moveTo(X(t), top + plotH); g.lineTo(X(t), top + plotH + 3); g.stroke();
    g.fillText(formatTick(t, xTicks.step), X(t), top + plotH + 5);
  }
  g.fillText(xLabel, left + plotW / 2, top + plotH + 15);
  g.strokeStyle = "#9aa3ad";
  g.strokeRect(left, top, plotW, plotH);

  // min-max band of binned curves, then the returns
  g.save();
  g.beginPath();
  g.rect(left, top, plotW, plotH);
  g.clip();
  if (curve.binned) {
    g.fillStyle = "rgba(127, 167, 217, 0.35)";
    g.beginPath();
    xs.forEach((x, i) => (i === 0 ? g.moveTo(X(x), Y(highs[i])) : g.lineTo(X(x), Y(highs[i]))));
    for (let i = xs.length - 1; i >= 0; i--) g.lineTo(X(xs[i]), Y(lows[i]));
    g.closePath();
    g.fill();
  }
  g.strokeStyle = "#3f77c0";
  g.lineWidth = 1.3;
  g.beginPath();
  xs.forEach((x, i) => (i === 0 ? g.moveTo(X(x), Y(ys[i])) : g.lineTo(X(x), Y(ys[i]))));
  g.stroke();
  if (xs.length === 1) {
    g.fillStyle = "#3f77c0";
    g.beginPath(); g.arc(X(xs[0]), Y(ys[0]), 2.5, 0, Math.PI * 2); g.fill();
  }
  g.restore();
}

function ticks(lo, hi, count) {
  const span = hi - lo;
  const step0 = span / count;
  const magnitude = Math.pow(10, Math.floor(Math.log10(step0)));
  const step = [1, 2, 2.5, 5, 10].map((m) => m * magnitude).find((s) => span / s <= count) || step0;
  const out = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  out.step = step;
  return out;
}

function formatTick(t, step) {
  const a = Math.abs(t);
  if (a >= 1e6 && step >= 1e5) return (t / 1e6).toFixed(step >= 1e6 ? 0 : 1) + "M";
  if (a >= 1e4 && step >= 1e3) return (t / 1e3).toFixed(0) + "k";
  const decimals = Math.max(0, Math.min(6, -Math.floor(Math.log10(step) + 1e-9)));
  const units = step / Math.pow(10, -decimals);
  return t.toFixed(decimals + (Math.abs(units - Math.round(units)) > 1e-6 ? 1 : 0));
}

// --- the lists of saved runs and maps -----------------------------------------------------------
async function refreshRuns() {
  try {
    const data = await api("GET", "/api/runs?limit=100");
    const body = $("runs");
    body.innerHTML = "";
    if (data.runs.length === 0) {
      body.innerHTML = '<tr class="empty"><td colspan="9">No runs yet: draw a map and press Train.</td></tr>';
    }
    for (const run of data.runs) {
      const tr = document.createElement("tr");
      tr.dataset.id = run.id;
      const cost = run.cost !== null && run.cost !== undefined
        ? `<span class="${run.optimal ? "ok" : "off"}">${formatCost(run.cost)}</span> / ${formatCost(run.optimal_cost)}`
        : run.optimal_cost ? `– / ${formatCost(run.optimal_cost)}` : "–";
      tr.innerHTML = `<td>${run.id}</td><td></td><td>${run.height}×${run.width}</td><td>${escapeHtml(run.learner)}</td>` +
        `<td><span class="badge ${run.status}">${run.status}</span></td><td>${cost}</td>` +
        `<td>${formatInt(run.episodes)}</td><td class="when">${formatDate(run.created)}</td>` +
        `<td class="actions"><button class="link open" type="button">Open</button>` +
        `<button class="link danger delete" type="button">${ACTIVE.has(run.status) ? "Cancel" : "Delete"}</button></td>`;
      tr.children[1].textContent = run.name;
      tr.querySelector(".open").addEventListener("click", () => openRun(run.id));
      tr.querySelector(".delete").addEventListener("click", () => deleteRun(run));
      body.appendChild(tr);
    }
    markCurrent();
    clearTimeout(state.runsTimer);
    if (data.runs.some((run) => ACTIVE.has(run.status))) state.runsTimer = setTimeout(refreshRuns, 3000);
  } catch (error) {
    notify(`Cannot list the runs: ${error.message}`, "error");
    clearTimeout(state.runsTimer);
    state.runsTimer = setTimeout(refreshRuns, 5000);
  }
}

function markCurrent() {
  document.querySelectorAll("#runs tr").forEach((tr) => {
    tr.classList.toggle("current", Number(tr.dataset.id) === state.runId);
  });
}

async function deleteRun(run) {
  const active = ACTIVE.has(run.status);
  if (!active && !confirm(`Delete run #${run.id} “${run.name}”?`)) return;
  try {
    await api("DELETE", `/api/runs/${run.id}`);
    if (!active && state.runId === run.id) {
      state.runId = null;
      history.replaceState(null, "", "#");
      resetRunCard(null);
      clearOverlay();
    }
  } catch (error) {
    notify(error.message, "error");
  }
  refreshRuns();
}

async function refreshMaps() {
  try {
    const data = await api("GET", "/api/maps?limit=100");
    const body = $("maps");
    body.innerHTML = "";
    if (data.maps.length === 0) {
      body.innerHTML = '<tr class="empty"><td colspan="5">No saved maps.</td></tr>';
    }
    for (const map of data.maps) {
      const tr = document.createElement("tr");
      tr.innerHTML = `<td>${map.id}</td><td></td><td>${map.height}×${map.width}</td><td class="when">${formatDate(map.updated)}</td>` +
        `<td class="actions"><button class="link open" type="button">Open</button>` +
        `<a class="link" href="/api/maps/${map.id}/file?format=ascii" download>.txt</a> ` +
        `<a class="link" href="/api/maps/${map.id}/file?format=movingai" download>.map</a>` +
        `<button class="link danger delete" type="button">Delete</button></td>`;
      tr.children[1].textContent = map.name;
      tr.querySelector(".open").addEventListener("click", () => openMap(map.id));
      tr.querySelector(".delete").addEventListener("click", () => deleteMap(map));
      body.appendChild(tr);
    }
  } catch (error) {
    notify(`Cannot list the maps: ${error.message}`, "error");
  }
}

async function openMap(mapId) {
  try {
    const map = await api("GET", `/api/maps/${mapId}`);
    state.mapId = map.id;
    state.mapName = map.name;
    $("map-name").value = map.name;
    loadRows(map.map, map.start, map.goal);
    history.replaceState(null, "", `#map=${map.id}`);
  } catch (error) {
    notify(error.message, "error");
  }
}

async function deleteMap(map) {
  if (!confirm(`Delete map #${map.id} “${map.name}”?`)) return;
  try {
    await api("DELETE", `/api/maps/${map.id}`);
    if (state.mapId === map.id) state.mapId = null;
  } catch (error) {
    notify(error.message, "error");
  }
  refreshMaps();
}

$("refresh-runs").addEventListener("click", () => { refreshRuns(); refreshMaps(); });

// --- formatting ---------------------------------------------------------------------------------
function formatInt(n) {
  return typeof n === "number" ? n.toLocaleString("en-US") : "–";
}
function formatSeconds(s) {
  if (typeof s !== "number") return "–";
  if (s < 1) return `${(s * 1000).toFixed(s < 0.01 ? 2 : 0)} ms`;
  if (s < 120) return `${s.toFixed(2)} s`;
  return `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`;
}
function formatCost(c) {
  return typeof c === "number" ? (Number.isInteger(c) ? String(c) : c.toFixed(3)) : "–";
}
function formatDate(seconds) {
  const d = new Date(seconds * 1000);
  const pad = (n) => String(n).padStart(2, "0");
  return `${d.getFullYear()}-${pad(d.getMonth() + 1)}-${pad(d.getDate())} ${pad(d.getHours())}:${pad(d.getMinutes())}`;
}
function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (ch) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[ch]);
}

// --- start --------------------------------------------------------------------------------------
async function start() {
  setMap(10, 10, new Uint8Array(100), [9, 0], [0, 9]);
  resetRunCard(null);
  try {
    state.info = await api("GET", "/api/info");
  } catch (error) {
    notify(`The server does not answer: ${error.message}`, "error", 0);
    return;
  }
  const learner = $("learner");
  for (const spec of state.info.learners) {
    const option = document.createElement("option");
    option.value = spec.name;
    option.textContent = spec.name;
    learner.appendChild(option);
  }
  learner.value = state.info.default_learner;
  for (const init of state.info.inits) {
    const option = document.createElement("option");
    option.value = init;
    option.textContent = init;
    $("init").appendChild(option);
  }
  $("rows").max = state.info.max_side;
  $("cols").max = state.info.max_side;
  $("time_limit").placeholder = `≤ ${state.info.run_time_limit} s`;
  updateForm();
  await Promise.all([refreshRuns(), refreshMaps()]);
  const match = /^#(run|map)=(\d+)$/.exec(location.hash);
  if (match && match[1] === "run") openRun(Number(match[2]));
  else if (match) openMap(Number(match[2]));
}

let resizeTimer = null;
window.addEventListener("resize", () => {
  clearTimeout(resizeTimer);
  resizeTimer = setTimeout(() => { layout(); charts.draw(); }, 100);
});

start();
