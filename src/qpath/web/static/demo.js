// The demonstration: a path from the start to the goal shown to the learner.
// The checks mirror the API's (qpath.learn.demo), in its words, so a bad step is explained at
// once; the server checks the demonstration again when the training is posted.
import { canvas, draw } from "./canvas.js";
import { currentLearner } from "./form.js";
import { $, blockedAt, cellText, lineCells, same, state } from "./model.js";

export const demoComplete = () => state.demo.length > 0 && same(state.demo[state.demo.length - 1], state.goal);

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

export function startDemoStroke(cell) {
  // pressing on the demonstration cuts it back to that cell; elsewhere it is the next step
  const at = state.demo.findLastIndex((c) => same(c, cell));
  let problem = null;
  if (at >= 0) state.demo.length = at + 1;
  else problem = extendDemo(cell);
  state.stroke = { demo: true, last: cell };
  showDemoMessage(problem);
  demoChanged();
}

export function demoStrokeTo(cell) {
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

export function checkDemo() {
  const problem = state.demo.length ? demoProblem() : null;
  if (problem) clearDemo(`The demonstration was cleared: ${problem}`);
}

export function clearDemo(message) {
  if (state.demo.length === 0) return;
  state.demo = [];
  showDemoMessage(message);
  demoChanged();
}

export function showDemoMessage(text) {
  const box = $("demo-message");
  box.textContent = text || "";
  box.hidden = !text;
}

export function demoChanged() {
  updateDemoStatus();
  draw();
}

export function updateDemoStatus() {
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

// The demonstration's own controls: its Clear button, Backspace on the map, and the corner
// cutting box (which changes what a legal step is).
export function bindDemo() {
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
}
