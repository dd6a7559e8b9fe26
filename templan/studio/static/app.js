// templan studio: the page's logic.  Plain JavaScript, no build step.
// Everything comes from the JSON API (docs/studio.md); names are always
// written with textContent, and the only HTML inserted is the model's SVG,
// drawn (and escaped) by templan.draw on the server.
//
// The page marks its own progress for the browser tests (and anyone curious):
// body[data-pending] counts the handlers still running (0: every answer has
// arrived and been drawn), body[data-version] is the state's version on screen,
// body[data-counting] is "1" while the server is still counting the plans.
"use strict";

const $ = (id) => document.getElementById(id);

const POLL_MS = 600;  // how often to ask for a count that is under way

const ui = {
  state: null,        // the last GET /api/state answer
  mode: "record",     // "record" or "check"
  drafts: { record: [], check: [] },  // the actions clicked so far, one sequence per mode
  guide: false,       // grey out all but the valid next actions
  valid: null,        // Set of valid next actions for the sequence, when guided
  guideToken: 0,      // ignores answers to older /api/next requests
  result: null,       // the last /api/check answer, for the sequence
  pending: 0,
  polling: null,      // the timer that asks for a count under way
  greeted: false,     // the "restored from" note was shown
};

// The sequence of the current mode (switching modes keeps each one's own).
function sequence() {
  return ui.drafts[ui.mode];
}

function busy(delta) {
  ui.pending += delta;
  document.body.dataset.pending = String(ui.pending);
}

// Run an event handler: body[data-pending] counts the handlers still running.
function task(handler) {
  return (...args) => {
    busy(1);
    let result;
    try {
      result = Promise.resolve(handler(...args));
    } catch (err) {
      result = Promise.reject(err);
    }
    return result.finally(() => busy(-1));
  };
}

async function api(method, path, body) {
  try {
    const options = { method, headers: {} };
    if (body !== undefined) {
      options.headers["Content-Type"] = "application/json";
      options.body = JSON.stringify(body);
    }
    const reply = await fetch(path, options);
    let data = null;
    try {
      data = await reply.json();
    } catch (err) {
      data = { error: { message: `the server answered ${reply.status}` } };
    }
    return { ok: reply.ok, status: reply.status, data };
  } catch (err) {
    return { ok: false, status: 0, data: { error: { message: "the studio server is not reachable" } } };
  }
}

function el(tag, className, text) {
  const node = document.createElement(tag);
  if (className) node.className = className;
  if (text !== undefined) node.textContent = text;
  return node;
}

function say(text, kind) {
  const box = $("message");
  box.replaceChildren();
  box.className = "message" + (kind ? " " + kind : "");
  if (Array.isArray(text)) {
    text.forEach((line, i) => box.appendChild(el(i === 0 ? "strong" : "div", "", line)));
  } else if (text) {
    box.textContent = text;
  }
}

function errorOf(reply) {
  return (reply.data && reply.data.error) || null;
}

function errorText(reply) {
  const error = errorOf(reply);
  return error ? error.message : `request failed (${reply.status})`;
}

function errorType(reply) {
  const error = errorOf(reply);
  return error ? error.type : null;
}

// A change refused because another tab changed the studio first: show the current state.
async function staleReload(what) {
  await loadState();
  say([`${what} was not done: another tab or window changed the studio first.`,
       "This page now shows the current state; nothing was changed. Try again if it still applies."], "warn");
}

// -- state ---------------------------------------------------------------------
async function loadState() {
  const reply = await api("GET", "/api/state");
  if (!reply.ok) {
    say(errorText(reply), "bad");
    return;
  }
  setState(reply.data);
}

function setState(state) {
  ui.state = state;
  renderAll();
  document.body.dataset.version = String(state.version);
  watchCount();
  if (!ui.greeted) {
    ui.greeted = true;
    const restored = state.save.restored;
    if (restored && (restored.demos || restored.answers)) {
      const parts = [`${restored.demos} demonstration${restored.demos === 1 ? "" : "s"}`];
      if (restored.answers) parts.push(`${restored.answers} answer${restored.answers === 1 ? "" : "s"}`);
      say(`Restored ${parts.join(" and ")} from ${restored.path}.`, "good");
    }
  }
}

function counting(state) {
  return Boolean(state && state.valid_plans && state.valid_plans.status === "counting");
}

// While the server counts the plans in the background, ask again now and then;
// the rest of the page stays usable meanwhile.
function watchCount() {
  const active = counting(ui.state);
  document.body.dataset.counting = active ? "1" : "0";
  if (!active || ui.polling !== null) return;
  ui.polling = setTimeout(async () => {
    const reply = await api("GET", "/api/state");
    ui.polling = null;
    if (!reply.ok) {  // the server stopped: say so once, and stop asking
      document.body.dataset.counting = "0";
      say(errorText(reply), "bad");
      return;
    }
    if (ui.state && reply.data.version === ui.state.version) {
      ui.state = reply.data;  // only the counts moved on: redraw them, keep the rest
      renderCounts();
      watchCount();
    } else {
      setState(reply.data);
    }
  }, POLL_MS);
}

function renderAll() {
  const state = ui.state;
  const source = state.source;
  const where = source.path
    ? `${source.name} · ${source.kind === "domain" ? "domain" : "demonstrations"} ${source.path}`
    : source.kind === "model" ? "a given model" : "new task";
  $("source").textContent = `${where} · ${state.actions.length} actions`;
  renderSave();
  const setup = state.can_set_actions && state.actions.length === 0;
  $("setup").hidden = !setup;
  $("studio").hidden = setup;
  setDownload($("download-model"), state.model !== null);
  setDownload($("download-domain"), state.actions.length > 0);
  if (setup) return;
  renderModel();
  renderQuestion();
  renderDemos();
  renderWork();
}

function renderSave() {
  const save = ui.state.save;
  const box = $("save-status");
  box.classList.remove("bad", "warn");
  if (save.error) {
    box.textContent = "Not saved: " + save.error;
    box.classList.add("bad");
  } else if (save.path) {
    box.textContent = `Saved to ${save.path}`;
  } else {
    box.textContent = "Not saved to a file (--save FILE)";
    box.classList.add("warn");
  }
  box.title = save.path && !save.error
    ? "Every change is saved to this file and read back when the studio starts again."
    : "Started without a session file: download your work before you close the page, " +
      "or start the studio with --save FILE.";
}

function setDownload(link, enabled) {
  link.classList.toggle("disabled", !enabled);
  link.setAttribute("aria-disabled", enabled ? "false" : "true");
  link.tabIndex = enabled ? 0 : -1;
}

// Work that leaving the page would lose: clicks not submitted, changes not saved.
function unsavedWork() {
  if (ui.drafts.record.length || ui.drafts.check.length) return true;
  return Boolean(ui.state && !ui.state.save.saved);
}

// -- the cards and the sequence ----------------------------------------------------
function renderWork() {
  const record = ui.mode === "record";
  $("mode-record").setAttribute("aria-selected", String(record));
  $("mode-check").setAttribute("aria-selected", String(!record));
  $("submit").hidden = !record;
  $("check").hidden = record;
  $("mode-hint").textContent = record
    ? "Click the actions in the order you do them, then submit the demonstration (Enter). Ctrl+Z takes back a click."
    : "Click the actions of a plan, then check it (Enter) against the model" +
      (ui.state.domain ? " and the domain's preconditions." : ".");
  renderCards();
  renderSequence();
}

function preconditionText(action) {
  const parts = [];
  if (action.after.length) parts.push("after " + action.after.join(", "));
  if (action.requires.length) parts.push("needs " + action.requires.join(", "));
  if (action.adds.length) parts.push("makes " + action.adds.join(", "));
  return parts.join(" · ");
}

function renderCards() {
  const box = $("cards");
  box.replaceChildren();
  const used = new Map(sequence().map((name, i) => [name, i + 1]));
  for (const action of ui.state.actions) {
    const card = el("button", "card");
    card.type = "button";
    card.dataset.action = action.name;
    card.appendChild(el("span", "card-name", action.name));
    const extra = preconditionText(action);
    if (extra) card.appendChild(el("span", "card-extra", extra));
    if (action.description) card.title = action.description;
    let enabled = true;
    if (used.has(action.name)) {
      card.classList.add("used");
      card.appendChild(el("span", "badge", String(used.get(action.name))));
      enabled = false;
    } else if (ui.guide && ui.valid !== null && !ui.valid.has(action.name)) {
      card.classList.add("greyed");
      enabled = false;
    } else if (ui.guide && ui.valid !== null) {
      card.classList.add("suggested");
    }
    card.disabled = !enabled;
    card.addEventListener("click", task(() => addAction(action.name)));
    box.appendChild(card);
  }
  box.dataset.guided = String(ui.guide);
}

function renderSequence() {
  const list = $("sequence");
  list.replaceChildren();
  const seq = sequence();
  const first = ui.result && ui.result.first ? ui.result.first.position : null;
  seq.forEach((name, i) => {
    const item = el("li", "chip");
    item.appendChild(el("span", "chip-number", String(i + 1)));
    item.appendChild(el("span", "chip-name", name));
    if (ui.result) {
      if (first === null || i < first) item.classList.add("ok");
      else if (i === first) item.classList.add("bad");
      else item.classList.add("after");
    }
    list.appendChild(item);
  });
  if (!seq.length) list.appendChild(el("li", "empty", "Click an action to start."));
  $("sequence-count").textContent = `${seq.length} of ${ui.state.actions.length}`;
  $("undo").disabled = !seq.length;
  $("clear").disabled = !seq.length;
  $("submit").disabled = seq.length !== ui.state.actions.length;
  $("check").disabled = !seq.length || (ui.state.model === null && ui.state.domain === null);
}

function sequenceChanged() {
  ui.result = null;
  if (ui.guide) {
    ui.valid = null;
    task(refreshGuide)();
  } else {
    $("facts").hidden = true;
  }
  renderWork();
}

function addAction(name) {
  const seq = sequence();
  if (seq.includes(name)) return;
  seq.push(name);
  say("");
  sequenceChanged();
}

function undoAction() {
  if (!sequence().length) return;
  sequence().pop();
  say("");
  sequenceChanged();
}

function clearSequence() {
  ui.drafts[ui.mode] = [];
  say("");
  sequenceChanged();
}

async function refreshGuide() {
  const token = ++ui.guideToken;
  const prefix = sequence().slice();
  const cards = $("cards");
  cards.dataset.pending = "1";
  const reply = await api("POST", "/api/next", { prefix });
  if (token !== ui.guideToken) return;  // the sequence changed meanwhile
  cards.dataset.undecided = "0";
  if (reply.ok) {
    ui.valid = new Set(reply.data.valid_next);
    showFacts(reply.data.facts);
    if (reply.data.done) say("Every action is done: this is a valid plan.", "good");
    else if (!reply.data.valid_next.length) say("No action can come next.", "bad");
  } else if (errorType(reply) === "BudgetExceededError") {
    ui.valid = null;  // cannot tell: every card stays clickable
    cards.dataset.undecided = "1";
    say(["Guide me cannot tell which actions avoid a dead end here:",
         "the planner ran out of its time budget. Every card stays clickable; Check a plan still finds broken preconditions."], "warn");
  } else {
    ui.valid = new Set();
    say(["This start cannot be completed:", errorText(reply)], "bad");
  }
  cards.dataset.guideFor = String(prefix.length);
  cards.dataset.pending = "0";
  renderCards();
}

function showFacts(facts) {
  const box = $("facts");
  if (!facts) {
    box.hidden = true;
    return;
  }
  box.hidden = false;
  box.textContent = "True now: " + (facts.length ? facts.join(", ") : "nothing");
}

// -- submitting and checking -----------------------------------------------------------
async function submitDemo() {
  if ($("submit").disabled || ui.mode !== "record") return;
  const reply = await api("POST", "/api/demos", { demo: sequence().slice(), version: ui.state.version });
  if (errorType(reply) === "StaleError") return staleReload("The demonstration");
  if (errorType(reply) === "DuplicateDemoError") {
    const error = errorOf(reply);
    ui.drafts.record = [];
    ui.result = null;
    sequenceChanged();
    flashDemo(error.id);
    say(`Already recorded, as demonstration ${error.index + 1}: nothing changed.`, "warn");
    return;
  }
  if (!reply.ok) {
    say(["The demonstration was not recorded:", errorText(reply)], "bad");
    return;
  }
  const data = reply.data;
  ui.drafts.record = [];
  ui.result = null;
  setState(data.state);
  const number = data.state.demos.length;
  const lines = [data.changed
    ? `Demonstration ${number} recorded: the model changed.`
    : `Demonstration ${number} recorded: the model already allowed it.`];
  for (const warning of data.warnings) lines.push("Precondition broken: " + warning);
  say(lines, data.warnings.length ? "warn" : "good");
  sequenceChanged();
}

async function checkPlan() {
  if ($("check").disabled || ui.mode !== "check") return;
  const plan = sequence().slice();
  const reply = await api("POST", "/api/check", { plan });
  if (!reply.ok) {
    say(["The plan could not be checked:", errorText(reply)], "bad");
    return;
  }
  const result = reply.data;
  ui.result = result;
  renderSequence();
  const lines = [];
  let kind = "bad";
  if (result.ok) {
    lines.push("Valid: the model" + (ui.state.domain ? " and the domain accept" : " accepts") + " this plan.");
    kind = "good";
  } else if (result.first) {
    const first = result.first;
    lines.push(`Step ${first.position + 1} (${first.action}) is not valid: ${first.reason}`);
    if (first.expected.length) lines.push("Valid there: " + first.expected.join(", "));
    for (const problem of result.problems) {
      if (problem.reason !== "missing" && problem.position !== first.position) {
        lines.push(problem.message);
      }
    }
  } else {
    const broken = result.problems.filter((problem) => problem.reason !== "missing");
    if (broken.length) {
      for (const problem of broken) lines.push(problem.message);
    } else {
      const missing = ui.state.actions.length - plan.length;
      lines.push(`Valid so far; ${missing} more action${missing === 1 ? "" : "s"} to go.`);
      kind = "warn";
    }
  }
  if (result.undecided) {
    lines.push(`From step ${result.undecided.position + 1} on, dead ends were not looked for: the planner ran out of its time budget.`);
    if (kind === "good") kind = "warn";
  }
  say(lines, kind);
}

// -- the model -----------------------------------------------------------------------
function renderCounts() {
  const state = ui.state;
  const model = state.model;
  const plans = state.valid_plans;
  let text = "";
  if (plans) {
    text = plans.count_text;
    if (state.domain && model) text += ` (the model alone: ${model.count_text})`;
  }
  $("plans").textContent = text;
  $("plans").classList.toggle("counting", counting(state));
  $("explain").textContent = (model && model.explain) || "";
}

function renderModel() {
  const state = ui.state;
  const model = state.model;
  $("no-model").hidden = model !== null;
  $("model-text").hidden = model === null;
  $("explain-box").hidden = model === null;
  renderCounts();
  const picture = $("model-svg");
  if (model) {
    $("model-text").textContent = model.notation;
    if (model.svg) picture.innerHTML = model.svg;
    else picture.replaceChildren(el("p", "hint", "The model is too large to draw here."));
    $("explain-box").hidden = !model.explain;
  } else if (state.domain && state.domain.svg) {
    picture.innerHTML = state.domain.svg;
    $("no-model").textContent = "No demonstration yet: the domain's preconditions alone decide.";
  } else {
    picture.replaceChildren();
  }
  fitPicture();
  const diff = $("diff");
  diff.hidden = !(model && model.diff);
  diff.textContent = model && model.diff ? "What the last change did:\n" + model.diff : "";
  const notes = state.domain ? state.domain.diagnostics : [];
  const box = $("diagnostics");
  box.hidden = !notes.length;
  box.replaceChildren(...notes.map((line) => el("p", "warning", line)));
}

function fitPicture() {
  const picture = $("model-svg");
  const svg = picture.querySelector("svg");
  const zoom = $("zoom");
  const natural = svg ? Number(svg.getAttribute("width")) : 0;
  zoom.hidden = !svg || natural <= picture.clientWidth;
  zoom.textContent = picture.classList.contains("fit") ? "Show at full size" : "Fit to the panel";
}

// -- the learner's question ------------------------------------------------------------
function renderQuestion() {
  const state = ui.state;
  const question = state.question;
  const panel = $("question-panel");
  panel.hidden = question === null;
  if (!question) return;
  $("question-number").textContent = `question ${question.number}`;
  $("question-text").textContent = question.explanation;
  const list = $("question-plan");
  list.replaceChildren();
  question.plan.forEach((name, i) => {
    const item = el("li", "chip");
    if (i >= question.span[0] && i <= question.span[1]) item.classList.add("moved");
    item.appendChild(el("span", "chip-number", String(i + 1)));
    item.appendChild(el("span", "chip-name", name));
    list.appendChild(item);
  });
  const note = $("question-domain");
  note.hidden = !question.domain_problems.length;
  note.textContent = question.domain_problems.length
    ? "The domain's preconditions reject this plan: " + question.domain_problems.join("; ")
    : "";
  const teaching = state.teaching;
  $("teaching-status").textContent = teaching && teaching.asked
    ? `${teaching.asked} answered so far, ${teaching.valid} of them valid.`
    : "Answering teaches the model what the demonstrations left open.";
}

async function answer(valid) {
  const number = ui.state.question.number;
  const reply = await api("POST", "/api/answer", { number, valid, version: ui.state.version });
  if (errorType(reply) === "StaleError") return staleReload("The answer");
  if (!reply.ok) {
    say(errorText(reply), "bad");
    await loadState();
    return;
  }
  setState(reply.data.state);
  say(valid ? "Thanks: the plan was added as a demonstration." : "Noted: the model will not allow that.", "good");
  sequenceChanged();
}

// -- the demonstrations ----------------------------------------------------------------
function renderDemos() {
  const demos = ui.state.demos;
  $("demo-count").textContent = demos.length ? `(${demos.length})` : "";
  $("no-demos").hidden = demos.length > 0;
  const list = $("demos");
  list.replaceChildren();
  demos.forEach((demo, i) => {
    const id = ui.state.demo_ids[i];
    const item = el("li", "demo");
    item.dataset.id = String(id);
    item.appendChild(el("span", "demo-number", String(i + 1)));
    item.appendChild(el("span", "demo-text", demo.join(" ")));
    const remove = el("button", "icon", "×");
    remove.type = "button";
    remove.title = `Delete demonstration ${i + 1}`;
    remove.setAttribute("aria-label", `Delete demonstration ${i + 1}`);
    remove.addEventListener("click", task(() => deleteDemo(id, i)));
    item.appendChild(remove);
    list.appendChild(item);
  });
}

function flashDemo(id) {
  const item = document.querySelector(`#demos .demo[data-id="${id}"]`);
  if (!item) return;
  item.classList.add("flash");
  item.scrollIntoView({ block: "nearest" });
}

async function deleteDemo(id, index) {
  const reply = await api("DELETE", `/api/demos/${id}?version=${ui.state.version}`);
  if (errorType(reply) === "StaleError") return staleReload(`Deleting demonstration ${index + 1}`);
  if (!reply.ok) {
    say(errorText(reply), "bad");
    return;
  }
  setState(reply.data.state);
  say(`Demonstration ${index + 1} deleted; the model was learned again.`, "good");
  sequenceChanged();
}

// -- setup -----------------------------------------------------------------------------
async function setActions(event) {
  event.preventDefault();
  const names = $("setup-actions").value.split(/[\s,]+/).filter((name) => name.length);
  const reply = await api("POST", "/api/actions", { actions: names, version: ui.state.version });
  if (errorType(reply) === "StaleError") return staleReload("Naming the actions");
  if (!reply.ok) {
    $("setup-message").textContent = errorText(reply);
    return;
  }
  $("setup-message").textContent = "";
  setState(reply.data.state);
  sequenceChanged();
}

// -- wiring ----------------------------------------------------------------------------
function setMode(mode) {
  if (mode === ui.mode) return;
  ui.mode = mode;  // each mode keeps its own sequence: a checked plan never becomes a demo
  ui.result = null;
  say("");
  sequenceChanged();
}

// Keys: Ctrl+Z (or Cmd+Z) takes back the last click, Enter submits or checks.
// Not while typing in a field, and Enter not on a focused button or link (it clicks them).
function onKey(event) {
  if (!ui.state || !$("setup").hidden) return;
  const target = event.target;
  const typing = target && (target.isContentEditable || ["INPUT", "TEXTAREA", "SELECT"].includes(target.tagName));
  if (typing || event.altKey) return;
  if ((event.ctrlKey || event.metaKey) && !event.shiftKey && event.key.toLowerCase() === "z") {
    event.preventDefault();
    task(undoAction)();
  } else if (event.key === "Enter" && !event.ctrlKey && !event.metaKey && !event.shiftKey) {
    if (target && ["BUTTON", "A", "SUMMARY"].includes(target.tagName)) return;
    event.preventDefault();
    task(ui.mode === "record" ? submitDemo : checkPlan)();
  }
}

document.addEventListener("DOMContentLoaded", () => {
  $("mode-record").addEventListener("click", task(() => setMode("record")));
  $("mode-check").addEventListener("click", task(() => setMode("check")));
  $("guide").addEventListener("change", task((event) => {
    ui.guide = event.target.checked;
    ui.valid = null;
    $("cards").dataset.guideFor = "";
    sequenceChanged();
  }));
  $("undo").addEventListener("click", task(undoAction));
  $("clear").addEventListener("click", task(clearSequence));
  $("submit").addEventListener("click", task(submitDemo));
  $("check").addEventListener("click", task(checkPlan));
  $("answer-yes").addEventListener("click", task(() => answer(true)));
  $("answer-no").addEventListener("click", task(() => answer(false)));
  $("setup-form").addEventListener("submit", task(setActions));
  $("zoom").addEventListener("click", () => {
    $("model-svg").classList.toggle("fit");
    fitPicture();
  });
  window.addEventListener("resize", fitPicture);
  document.addEventListener("keydown", onKey);
  window.addEventListener("beforeunload", (event) => {
    if (!unsavedWork()) return;
    event.preventDefault();
    event.returnValue = "";  // older browsers need it to ask
  });
  for (const link of [$("download-model"), $("download-domain")]) {
    link.addEventListener("click", (event) => {
      if (link.classList.contains("disabled")) event.preventDefault();
    });
  }
  $("guide").checked = false;
  task(loadState)();
});
