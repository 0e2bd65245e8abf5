// pwdsim serve: the page. Plain JavaScript, no build step, nothing from the network.
// Every check, optimum and training is the server's (the pwdsim library); this file only
// shows them: it keeps the file as opened and the fields edited, and asks the server.
"use strict";

const CONFIG = JSON.parse(document.getElementById("config").textContent);
const LEVEL_NAMES = { high: "High", medium: "Medium", low: "Low" };
const DIFFICULTIES = ["easy", "moderate", "difficult"];
const TYPED = ["relevant", "irrelevant"];
const TOP = [
  ["name", "Name", "text"], ["cognition", "Cognition", "select"],
  ["description", "Description", "text", "wide"], ["source", "Source of the numbers", "text", "wide"],
];
const CLINICAL = [
  ["clinical.mmse", "MMSE score (0-30)", "text"], ["clinical.moca", "MoCA score (0-30)", "text"],
  ["clinical.cdr", "CDR global score (0, 0.5, 1, 2 or 3)", "text"],
  ["clinical.notes", "Clinical notes", "text", "wide"],
];
const SEVERITY_WORD = { error: "✕ Error", warning: "! Warning", waived: "– Waived" };

const $ = (id) => document.getElementById(id);
let current = null;   // {path, text, sha256, mtime_ns, form}: the file as opened
let edits = {};       // field -> value typed, for the fields that differ from the file
let checkTimer = null;
let requestNumber = 0;
let recommendNumber = 0;
let recommending = false;       // one recommendation at a time: a fitted profile's takes seconds
let recommendAgain = false;     // the text changed while one was computed: ask again after it
let lastRecommendation = null;  // the latest /api/recommend answer, kept while a new one comes
let lastSaid = null;            // level -> "label settled" last shown, to announce changes only
let checked = false;            // the messages shown are a check's of the text as it stands
let lastSolutions = null;       // the latest check's optimum per level (for Train's sentence)

async function call(method, url, body) {
  // Every answer is read once, as text, then parsed: a body cannot be read twice, and an
  // answer that is not the JSON the page expects (a proxy's page, a crash) is a failure
  // with what the server said, never taken for success. status 0: no answer at all.
  let response, raw;
  try {
    response = await fetch(url, {
      method, headers: { "Content-Type": "application/json", "X-Pwdsim-Token": CONFIG.token },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    raw = await response.text();
  } catch (e) {
    return { status: 0, ok: false, data: { error: "the server did not answer (is pwdsim serve still running?)" } };
  }
  let data = null;
  try { data = JSON.parse(raw); } catch (e) { data = null; }
  if (data === null || typeof data !== "object" || Array.isArray(data)) {
    const said = raw.replace(/<[^>]*>/g, " ").replace(/\s+/g, " ").trim().slice(0, 200);
    data = { error: said || "an empty answer" };
    return { status: response.status, ok: false, data };
  }
  const ok = response.ok && !data.error;
  if (!ok && !data.error) data.error = `status ${response.status}`;
  return { status: response.status, ok, data };
}

function failure(answer) {
  // What a failed request is named with: the server's own words and its status.
  return answer.status === 0 ? answer.data.error
    : `the server said "${answer.data.error}" (status ${answer.status})`;
}

function announce(text) {
  const status = $("status");
  status.textContent = "";
  setTimeout(() => { status.textContent = text; }, 30);
}

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") node.className = v;
    else if (k === "text") node.textContent = v;
    else if (v !== null && v !== undefined && v !== false) node.setAttribute(k, v);
  }
  for (const child of children) node.append(child);
  return node;
}

const fieldId = (key) => "f-" + key.replace(/\./g, "-");
const msgId = (key) => "m-" + (key || "general").replace(/\./g, "-");

// ---- the list of profiles ------------------------------------------------------------------

const plural = (n, word) => `${n} ${word}${n === 1 ? "" : "s"}`;

function statusWord(status, errors, warnings) {
  // The list's word for a file, from the same counts as the form's summary.
  return status === "ok" ? "✓ ok" : status === "warning" ? `! ${plural(warnings, "warning")}`
    : `✕ ${plural(errors, "error")}` + (warnings ? `, ${plural(warnings, "warning")}` : "");
}

async function loadList() {
  const answer = await call("GET", "api/profiles");
  const list = $("profiles");
  if (!answer.ok) {
    list.replaceChildren(el("li", { class: "msg error", role: "alert",
                                    text: `✕ Could not list the folder: ${failure(answer)}.` }));
    return;
  }
  const data = answer.data;
  list.replaceChildren();
  for (const file of data.files) {
    const word = statusWord(file.status, file.errors, file.warnings);
    const button = el("button", { type: "button", "data-path": file.path,
                                  "aria-current": current && current.path === file.path ? "true" : null },
                      file.path, el("span", { class: "badge " + file.status, text: word }));
    button.addEventListener("click", () => openProfile(file.path));
    list.append(el("li", {}, button));
  }
  if (!data.files.length) list.append(el("li", { text: "No .yaml files here yet." }));
  const select = $("new-from");
  if (!select.options.length) {
    for (const name of data.builtins) select.append(el("option", { value: name, text: name }));
    select.value = data.builtins.includes("moderate") ? "moderate" : data.builtins[0];
  }
}

async function openProfile(path) {
  if (current && Object.keys(edits).length && current.path !== path &&
      !confirm(`Discard your unsaved edits to ${current.path}?`)) return;
  const answer = await call("POST", "api/open", { path });
  if (!answer.ok) { showGeneralError(`Could not open ${path}: ${failure(answer)}`); return; }
  opened(answer.data);
  $("form-heading").focus();
}

function opened(data) {
  current = { path: data.path, text: data.text, sha256: data.sha256, mtime_ns: data.mtime_ns,
              form: data.form };
  edits = {};
  lastRecommendation = null;
  lastSaid = null;
  $("conflict").hidden = true;
  $("save-message").textContent = "";
  $("intro").hidden = true;
  $("form-heading").textContent = `Profile ${data.path}`;
  buildForm(data.form);
  render(data);
  loadList();
}

// ---- the form --------------------------------------------------------------------------------

function fieldBlock(key, label, kind, wide, value, options) {
  const id = fieldId(key);
  const input = kind === "select"
    ? el("select", { id, "data-key": key, "aria-describedby": msgId(key) },
         ...options.map((o) => el("option", { value: o, text: o })))
    : el("input", { id, "data-key": key, autocomplete: "off", "aria-describedby": msgId(key) });
  input.value = value ?? "";
  input.addEventListener(kind === "select" ? "change" : "input", edited);
  return el("div", { class: "field" + (wide ? " wide" : "") },
            el("label", { for: id, text: label }), input, el("div", { id: msgId(key) }));
}

function buildForm(form) {
  const profileForm = $("profile-form");
  if (!form) {
    profileForm.hidden = true;
    return;
  }
  profileForm.hidden = false;
  const v = form.values;
  $("top-fields").replaceChildren(...TOP.map(([key, label, kind, wide]) =>
    fieldBlock(key, label, kind, wide, v[key], form.cognitions)));
  $("clinical-fields").replaceChildren(...CLINICAL.map(([key, label, kind, wide]) =>
    fieldBlock(key, label, kind, wide, v[key])));
  $("waiver-fields").replaceChildren(...Object.entries(form.rules).map(([rule, words]) =>
    fieldBlock(`waivers.${rule}`, `Why this person breaks ${rule}: ${words}`, "text", true,
               v[`waivers.${rule}`])));
  // Closed unless the file waives a rule: most people keep every rule.
  $("waivers-details").open = updateWaiverSummary() > 0;
  const tables = [];
  for (const level of form.levels) {
    const table = el("table", { class: "rates", id: "t-" + level },
                     el("caption", { text: `${LEVEL_NAMES[level]} engagement` }));
    table.append(el("thead", {}, el("tr", {},
      el("th", { scope: "col", text: "question" }), el("th", { scope: "col", text: "relevant" }),
      el("th", { scope: "col", text: "irrelevant" }), el("th", { scope: "col" }, "none", el("span", { class: "computed", text: " (computed)" })))));
    const body = el("tbody");
    DIFFICULTIES.forEach((difficulty, row) => {
      const cell = `responses.${level}.${difficulty}`;
      const tr = el("tr", {}, el("th", { scope: "row", text: difficulty }));
      TYPED.forEach((outcome, col) => {
        const key = `${cell}.${outcome}`;
        const input = el("input", { id: fieldId(key), "data-key": key, "data-level": level,
                                    "data-row": row, "data-col": col, inputmode: "decimal",
                                    autocomplete: "off", "aria-describedby": `${msgId(key)} ${msgId(cell)}` });
        input.value = v[key] ?? "";
        input.addEventListener("input", edited);
        input.addEventListener("paste", pasted);
        input.setAttribute("enterkeyhint", "next");
        const label = el("label", { for: fieldId(key), class: "visually-hidden",
                                    text: `${LEVEL_NAMES[level]} engagement, ${difficulty} question, ${outcome}` });
        tr.append(el("td", {}, label, input));
      });
      tr.append(el("td", {}, el("output", { id: "none-" + cell.replace(/\./g, "-"),
                                            "aria-label": `${LEVEL_NAMES[level]} engagement, ${difficulty} question, no response, computed` })));
      body.append(tr);
      // The row's messages under it, across the table: on a phone a column beside the cells
      // would push the page sideways.
      body.append(el("tr", { class: "msgrow" }, el("td", { colspan: "4", class: "messages" },
        ...TYPED.map((o) => el("div", { id: msgId(`${cell}.${o}`) })), el("div", { id: msgId(cell) }))));
    });
    table.append(body);
    tables.push(el("div", { class: "level-block" }, table, el("div", { id: msgId(`responses.${level}`) })));
  }
  tables.push(el("div", { id: msgId("responses") }));
  $("tables").replaceChildren(...tables);
  $("dynamics").hidden = !form.dynamics;
  $("dynamics-text").textContent = form.dynamics_text || "";
  buildDynamics(form);
  buildCaregiver(form);
  buildSensors(form);
  updateNone();
}

const AFTER = { no_follow_up: "after no follow-up question", relevant: "after a relevant answer",
                irrelevant: "after an irrelevant answer", none: "after no response" };
const NEXT = ["high", "medium", "low"];

function numberInput(key, label, extra = {}) {
  const input = el("input", { id: fieldId(key), "data-key": key, inputmode: "decimal",
                              autocomplete: "off", enterkeyhint: "next", "aria-describedby": msgId(key), ...extra });
  input.value = current.form.values[key] ?? "";
  input.addEventListener("input", edited);
  return [el("label", { for: fieldId(key), class: "visually-hidden", text: label }), input];
}

function buildDynamics(form) {
  // The dynamics rows as the file writes them: a table per engagement level, a row per
  // outcome (per outcome and difficulty where the file gives them so), a column per next level.
  if (!form.dynamics) {
    $("dynamics-top").replaceChildren();
    $("dynamics-tables").replaceChildren();
    return;
  }
  const v = form.values;
  const start = el("table", { class: "rates dyn", id: "t-dynamics-start" },
    el("caption", { text: "Engagement at the start of a session" }),
    el("thead", {}, el("tr", {}, ...NEXT.map((n) => el("th", { scope: "col", text: n })))),
    el("tbody", {}, el("tr", {}, ...NEXT.map((n) => el("td", {},
      ...numberInput(`dynamics.start.${n}`, `Start of a session: ${n} engagement`)))),
      el("tr", { class: "msgrow" }, el("td", { colspan: "3", class: "messages" },
        el("div", { id: msgId("dynamics.start") }), ...NEXT.map((n) => el("div", { id: msgId(`dynamics.start.${n}`) }))))));
  $("dynamics-top").replaceChildren(
    fieldBlock("dynamics.turns", "Turns (questions) per session", "text", false, v["dynamics.turns"]),
    fieldBlock("dynamics.source", "Where these numbers come from", "text", true, v["dynamics.source"]),
    el("div", { class: "wide" }, start, el("div", { id: msgId("dynamics") })));
  const tables = [];
  for (const level of NEXT) {
    const rows = form.dynamics_rows.filter((r) => r.level === level);
    if (!rows.length) continue;
    const body = el("tbody");
    for (const row of rows) {
      const words = AFTER[row.outcome] + (row.difficulty ? ` to ${row.difficulty === "easy" ? "an" : "a"} ${row.difficulty} question` : "");
      body.append(el("tr", {}, el("th", { scope: "row", text: words }), ...NEXT.map((n) => el("td", {},
        ...numberInput(`${row.path}.${n}`, `From ${level} engagement, ${words}: next ${n} engagement`)))));
      body.append(el("tr", { class: "msgrow" }, el("td", { colspan: "4", class: "messages" },
        el("div", { id: msgId(row.path) }), ...NEXT.map((n) => el("div", { id: msgId(`${row.path}.${n}`) })))));
    }
    tables.push(el("div", { class: "level-block" },
      el("table", { class: "rates dyn", id: `t-dynamics-${level}` },
        el("caption", { text: `From ${level} engagement, the next turn's engagement` }),
        el("thead", {}, el("tr", {}, el("th", { scope: "col", text: "what happened" }),
          ...NEXT.map((n) => el("th", { scope: "col", text: n })))), body),
      el("div", { id: msgId(`dynamics.engagement.${level}`) })));
  }
  tables.push(el("div", { id: msgId("dynamics.engagement") }));
  $("dynamics-tables").replaceChildren(...tables);
}

function buildCaregiver(form) {
  // The caregiver's numbers and the safety limits, as fields; the two engagement rows (after a
  // visit, after a call nobody answered) as a table like the dynamics rows.
  $("caregiver").hidden = !form.caregiver;
  if (!form.caregiver) {
    $("caregiver-fields").replaceChildren();
    $("caregiver-tables").replaceChildren();
    return;
  }
  const v = form.values;
  const fields = [["caregiver.cost", "Cost of a call (reward points)"],
                  ["caregiver.comes", "Chance the caregiver comes when called (0-1)"],
                  ["safety.low_turns", "At most this many turns a session at low engagement"],
                  ["safety.calls", "At most this many calls a session (optional)"]];
  $("caregiver-fields").replaceChildren(
    ...fields.map(([key, label]) => fieldBlock(key, label, "text", false, v[key])),
    fieldBlock("caregiver.source", "Where these numbers come from", "text", true, v["caregiver.source"]),
    el("div", { id: msgId("caregiver"), class: "wide" }), el("div", { id: msgId("safety"), class: "wide" }));
  const rows = [["caregiver.after", "after a visit"], ["caregiver.otherwise", "after a call nobody answered (empty: the no-follow-up row)"]];
  const body = el("tbody");
  for (const [key, words] of rows) {
    body.append(el("tr", {}, el("th", { scope: "row", text: words }), ...NEXT.map((n) => el("td", {},
      ...numberInput(`${key}.${n}`, `Caregiver, ${words}: ${n} engagement`)))));
    body.append(el("tr", { class: "msgrow" }, el("td", { colspan: "4", class: "messages" },
      el("div", { id: msgId(key) }), ...NEXT.map((n) => el("div", { id: msgId(`${key}.${n}`) })))));
  }
  $("caregiver-tables").replaceChildren(el("table", { class: "rates dyn", id: "t-caregiver" },
    el("caption", { text: "The person's engagement after a call" }),
    el("thead", {}, el("tr", {}, el("th", { scope: "col", text: "after" }),
      ...NEXT.map((n) => el("th", { scope: "col", text: n })))), body));
}

function buildSensors(form) {
  // Each sensor as the file writes it: its cost, when it is read and its source as fields;
  // what it reads at each engagement level as a table like the dynamics rows (a row per
  // true level, a column per reading), checked as you type.
  const sensors = form.sensors || [];
  $("sensors").hidden = !sensors.length;
  const v = form.values;
  const blocks = [];
  for (const sensor of sensors) {
    const base = `sensors.${sensor.name}`;
    const body = el("tbody");
    for (const level of sensor.levels) {
      const words = `when the person is at ${level} engagement`;
      body.append(el("tr", {}, el("th", { scope: "row", text: words }), ...NEXT.map((n) => el("td", {},
        ...numberInput(`${base}.reads.${level}.${n}`, `Sensor ${sensor.name}, ${words}: reads ${n}`)))));
      body.append(el("tr", { class: "msgrow" }, el("td", { colspan: "4", class: "messages" },
        el("div", { id: msgId(`${base}.reads.${level}`) }),
        ...NEXT.map((n) => el("div", { id: msgId(`${base}.reads.${level}.${n}`) })))));
    }
    blocks.push(el("div", { class: "level-block", id: `sensor-${sensor.name}` },
      el("h3", { text: `Sensor ${sensor.name}` }),
      el("div", { class: "grid" },
        fieldBlock(`${base}.cost`, "Cost of a reading (reward points)", "text", false, v[`${base}.cost`]),
        fieldBlock(`${base}.when`, "When it is read: every-turn or on-request", "text", false, v[`${base}.when`]),
        fieldBlock(`${base}.source`, "Where these numbers come from", "text", true, v[`${base}.source`])),
      el("table", { class: "rates dyn", id: `t-sensor-${sensor.name}` },
        el("caption", { text: `What ${sensor.name} reads` }),
        el("thead", {}, el("tr", {}, el("th", { scope: "col", text: "the person is" }),
          ...NEXT.map((n) => el("th", { scope: "col", text: `reads ${n}` })))), body),
      el("div", { id: msgId(`${base}.reads`) }), el("div", { id: msgId(base) })));
  }
  blocks.push(el("div", { id: msgId("sensors") }));
  $("sensor-tables").replaceChildren(...(sensors.length ? blocks : []));
}

function updateWaiverSummary() {
  // The folded waivers say which rules are waived, as typed.
  const waived = [...document.querySelectorAll("input[data-key^='waivers.']")]
    .filter((input) => input.value.trim()).map((input) => input.dataset.key.slice(8));
  $("waivers-summary").textContent = "Rules this person really breaks (waivers): " +
    (waived.length ? waived.join(", ") : "none");
  return waived.length;
}

function edited(event) {
  const key = event.target.dataset.key;
  const value = event.target.value;
  const original = current.form.values[key] ?? "";
  if (value === original) delete edits[key]; else edits[key] = value;
  if (key.startsWith("responses.")) updateNone();
  if (key.startsWith("waivers.")) updateWaiverSummary();
  scheduleCheck();
}

function updateNone() {
  // What the file's none would be: 1 - relevant - irrelevant, shown as the person types
  // (the server writes it exactly, in decimals, where the file gives none).
  for (const output of document.querySelectorAll("output[id^='none-']")) {
    const cell = output.id.slice(5).replace(/-/g, ".");
    const [r, i] = TYPED.map((o) => $(fieldId(`${cell}.${o}`)).value.trim());
    const rest = 1 - Number(r) - Number(i);
    output.textContent = r.includes("..") || i.includes("..") ? "the rest"
      : r !== "" && i !== "" && Number.isFinite(rest) ? String(Number(rest.toFixed(10))) : "–";
  }
}

async function pasted(event) {
  // A block copied from a spreadsheet: rows of tab-separated cells, filled in from this cell
  // rightwards and downwards (a third column, none, is computed and skipped). Each number is
  // read as pwdsim import reads it (the server's pasted_block): 0,55 is 0.55, a block of
  // percentages is divided by 100. One number with a decimal comma alone is read so too.
  const text = (event.clipboardData || window.clipboardData).getData("text");
  if (!/[\t\n]/.test(text.trim()) && !/^\s*[-+]?[0-9]*,[0-9]+\s*$/.test(text)) return;
  event.preventDefault();
  const start = event.target;
  const level = start.dataset.level;
  const answer = await call("POST", "api/paste", { text });
  if (!answer.ok || !Array.isArray(answer.data.rows)) {
    announce(`Not pasted: could not read the cells: ${failure(answer)}.`);
    $("save-message").textContent = `✕ Not pasted: could not read the cells: ${failure(answer)}.`;
    return;
  }
  const rows = answer.data.rows;
  let filled = 0;
  rows.forEach((cells, i) => {
    const row = Number(start.dataset.row) + i;
    if (row >= DIFFICULTIES.length) return;
    cells.forEach((value, j) => {
      const col = Number(start.dataset.col) + j;
      if (col >= TYPED.length) return;
      const input = $(fieldId(`responses.${level}.${DIFFICULTIES[row]}.${TYPED[col]}`));
      input.value = value;
      input.dispatchEvent(new Event("input"));
      filled += 1;
    });
  });
  const notes = answer.data.notes.length ? ` (${answer.data.notes.join("; ")})` : "";
  announce(`pasted ${filled} value${filled === 1 ? "" : "s"} into the ${level} engagement table${notes}`);
  if (notes) $("save-message").textContent = `Pasted${notes}.`;
}

function scheduleCheck() {
  clearTimeout(checkTimer);
  checkTimer = setTimeout(checkNow, 250);
}

async function checkNow() {
  if (!current) return;
  const number = ++requestNumber;
  checked = false;  // until this check's answer is shown
  const answer = await call("POST", "api/check",
                            { path: current.path, text: current.text, edits });
  if (number !== requestNumber) return;  // a later check is on its way
  if (!answer.ok || !answer.data.validation) { checkFailed(failure(answer)); return; }
  render(answer.data);
}

function checkFailed(why) {
  // Nothing the page showed before stands: the messages, the optimum and the advice were
  // for other numbers. Say so where they were.
  checked = false;
  for (const box of document.querySelectorAll("[id^='m-']")) box.replaceChildren();
  for (const input of document.querySelectorAll("[data-key]")) {
    input.removeAttribute("aria-invalid");
    input.classList.remove("has-warning");
  }
  const text = `✕ Could not check the profile: ${why}. Nothing below is checked until a ` +
    "check succeeds; edit a cell to try again.";
  $("general").replaceChildren(el("p", { class: "summary error", id: "summary", role: "alert", text }));
  renderSolutions(null, "Not shown: the profile could not be checked.");
  recommendNumber += 1; recommendAgain = false; lastRecommendation = null; lastSaid = null;
  $("train").disabled = true;
  $("plan").disabled = true;
  markOpenFile(null);
  announce(text);
}

// ---- messages, optimum -------------------------------------------------------------------

function showGeneralError(text) {
  $("general").replaceChildren(el("p", { class: "msg error", role: "alert", text: "✕ " + text }));
  announce(text);
}

function messageNode(d, places) {
  // The place as a clinician names it first, the file's line as a detail.
  const where = d.line ? ` (line ${d.line}, column ${d.col} of ${d.file} as saved)` : "";
  const place = (places && places[d.where]) || d.where;
  const node = el("p", { class: "msg " + d.severity },
                  el("strong", { text: SEVERITY_WORD[d.severity] + ": " }),
                  (place ? place + ": " : "") + d.message);
  if (d.rule && !d.message.includes(`[rule ${d.rule}`)) {
    node.append(" ", el("span", { class: "rule", text: `rule: ${d.rule}` }));
  }
  const waiver = d.rule && d.severity !== "waived" && document.getElementById(fieldId(`waivers.${d.rule}`));
  if (waiver) {
    // A person who really breaks the rule: record why, and the rule is waived.
    const button = el("button", { type: "button", class: "waive", text: `Waive ${d.rule}…` });
    button.addEventListener("click", () => {
      $("waivers-details").open = true;
      waiver.scrollIntoView({ block: "center" });
      waiver.focus();
    });
    node.append(" ", button);
  }
  node.append(el("span", { class: "where", text: where }));
  return node;
}

function placeFor(where) {
  // The message box of the field, else of its cell, level or section, else the general one.
  let key = where;
  while (key) {
    const box = document.getElementById(msgId(key));
    if (box) return box;
    key = key.includes(".") ? key.slice(0, key.lastIndexOf(".")) : "";
  }
  return $("general");
}

function render(data) {
  for (const box of document.querySelectorAll("[id^='m-']")) box.replaceChildren();
  $("general").replaceChildren();
  for (const input of document.querySelectorAll("[data-key]")) {
    input.removeAttribute("aria-invalid");
    input.classList.remove("has-warning");
  }
  const file = data.validation.files[0];
  const diagnostics = file.diagnostics;
  for (const d of diagnostics) {
    placeFor(d.where).append(messageNode(d, data.places));
    const key = d.where;
    const own = document.getElementById(fieldId(key));
    // a row's message (a cell of the table, a dynamics row) marks each of its inputs
    const inputs = own ? [own] : key && key.split(".").length >= 3
      ? [...document.querySelectorAll(`[data-key^="${CSS.escape(key)}."]`)] : [];
    for (const input of inputs) {
      if (d.severity === "error") input.setAttribute("aria-invalid", "true");
      else if (d.severity === "warning") input.classList.add("has-warning");
    }
  }
  checked = true;
  markOpenFile(file);
  const errors = diagnostics.filter((d) => d.severity === "error").length;
  const warnings = diagnostics.filter((d) => d.severity === "warning").length;
  const waived = diagnostics.filter((d) => d.severity === "waived").length;
  const summary = (errors ? `✕ ${plural(errors, "error")}, ${plural(warnings, "warning")}`
    : warnings ? `! no errors, ${plural(warnings, "warning")} (shown at their cells)`
      : "✓ no problems: the profile is valid") + (waived ? `; ${plural(waived, "rule")} waived` : "");
  $("general").prepend(el("p", { class: "summary " + file.status, id: "summary", text: summary }));
  if (!data.form) {
    $("general").append(el("p", { class: "msg error", text: "This file cannot be shown as a form " +
      "until the problems above are fixed in a text editor; then choose it again." }));
  }
  const first = diagnostics.find((d) => d.severity === "error");
  const firstPlace = first && ((data.places && data.places[first.where]) || first.where);
  announce(first ? `${summary}. ${firstPlace ? firstPlace + ": " : ""}${first.message}` : summary);
  lastSolutions = data.solutions;
  renderSolutions(data.solutions);
  if (data.solutions) recommendNow();
  else { recommendNumber += 1; recommendAgain = false; lastRecommendation = null; }  // drop one on its way
  $("save").disabled = !data.form;
  $("train").disabled = !data.solutions;
  $("plan").disabled = !data.solutions;
}

function markOpenFile(file) {
  // The list's entry of the open file says what the form says: the same check, of the text
  // as it stands (with "not saved" while the form has edits), or that it could not be checked.
  if (!current) return;
  const button = document.querySelector(`#profiles button[data-path="${CSS.escape(current.path)}"]`);
  if (!button) return;
  const badge = button.querySelector(".badge");
  const edited = Object.keys(edits).length ? " (not saved)" : "";
  if (!file) {
    badge.className = "badge error";
    badge.textContent = "✕ not checked";
    return;
  }
  const errors = file.diagnostics.filter((d) => d.severity === "error").length;
  const warnings = file.diagnostics.filter((d) => d.severity === "warning").length;
  badge.className = "badge " + file.status;
  badge.textContent = statusWord(file.status, errors, warnings) + edited;
}

function renderSolutions(solutions, why) {
  const box = $("solutions");
  if (!solutions) {
    box.replaceChildren(el("p", { text: why || "Shown when the profile has no errors: fix the errors first." }));
    return;
  }
  const note = current && current.form && current.form.dynamics
    ? [el("p", { class: "hint", text: "For one exchange at each engagement level, as in the " +
        "paper. This profile also has sessions: pwdsim solve shows the best plan for a whole " +
        "session." })] : [];
  box.replaceChildren(...note, ...solutions.map((level) => {
    const best = level.optimal_labels.join(" or ");
    const gap = level.gap === null ? "" : `, ${level.gap.toFixed(4)} points ahead of the next best`;
    return el("div", { class: "solution", id: "solution-" + level.engagement },
              el("h3", { text: `${LEVEL_NAMES[level.engagement] || level.engagement} engagement` }),
              el("p", {}, "Best follow-up: ", el("span", { class: "best", id: "best-" + level.engagement, text: best }),
                 ` (expected reward ${level.v_star.toFixed(4)} points per question${gap})`),
              el("p", { class: "words", text: level.optimal_words.join(" Or: ") }),
              el("div", { class: "recommendation", id: "rec-" + level.engagement }),
              barChart(level));
  }), el("p", { class: "hint", id: "rec-note" }));
  if (lastRecommendation) renderRecommendation(lastRecommendation, false);
}

// ---- the recommendation: pwdsim recommend's, beside each level's optimum --------------------

async function recommendNow() {
  // Asked after each check that gives an optimum: a fitted profile's analysis takes seconds,
  // and the checks do not wait for it. One is asked at a time: text changed meanwhile is
  // asked for when it returns (and its answer, now stale, dropped), so keys typed while a
  // fitted profile's analysis runs do not pile up analyses on the server.
  for (const box of document.querySelectorAll(".recommendation")) box.setAttribute("aria-busy", "true");
  if (recommending) { recommendAgain = true; return; }
  recommending = true;
  const number = ++recommendNumber;
  let answer;
  try {
    answer = await call("POST", "api/recommend", { path: current.path, text: current.text, edits });
  } catch (e) {
    answer = { status: 0, ok: false, data: { error: String(e) } };
  } finally {
    recommending = false;
  }
  if (recommendAgain) { recommendAgain = false; recommendNow(); return; }
  if (number !== recommendNumber) return;
  if (!answer.ok || !("recommendation" in answer.data || "session_lines" in answer.data)) {
    recommendFailed(failure(answer));
    return;
  }
  lastRecommendation = answer.data;
  renderRecommendation(answer.data, true);
}

function recommendFailed(why) {
  // No verdict stands: say at each level that there is none, and why, once.
  lastRecommendation = null;
  lastSaid = null;
  for (const box of document.querySelectorAll(".recommendation")) {
    box.removeAttribute("aria-busy");
    box.replaceChildren(el("p", { class: "msg error", text: "✕ No recommendation: it could not be computed." }));
  }
  const note = $("rec-note");
  if (note) note.textContent = `✕ Could not compute the recommendation: ${why}.`;
  $("rec-status").textContent = `Could not compute the recommendation: ${why}.`;
}

function shareText(share) {
  // As pwdsim recommend prints it: 87%, 99.8%, 100%.
  if (share >= 1) return "100%";
  return share >= 0.995 || share < 0.01 ? `${(share * 100).toFixed(1)}%` : `${Math.round(share * 100)}%`;
}

function renderRecommendation(data, fresh) {
  const rec = data.recommendation;
  const note = $("rec-note");
  if (!note) return;
  for (const box of document.querySelectorAll(".recommendation")) {
    box.removeAttribute("aria-busy");
    box.replaceChildren();
  }
  if (data.session_lines) {
    // A session profile: the plan of a whole session, in words, as pwdsim recommend says it.
    note.replaceChildren(el("strong", { text: "The plan for a whole session" }),
      el("ul", { class: "session-plan", id: "session-plan" },
         ...data.session_lines.map((line) => el("li", { text: line.trim() }))),
      `${data.command} gives the same.`);
    return;
  }
  if (!rec) {
    note.textContent = data.refused ? `No recommendation for this profile: ${data.refused}.` : "";
    return;
  }
  const exact = rec.source === "point";
  note.textContent = exact ? "" : `Recommendation and how settled it is: over ` +
    `${rec.draws.toLocaleString("en")} profiles drawn from the ranges or counts (seed ${rec.seed}); ` +
    `${data.command} gives the same.`;
  const said = {};
  const changed = [];
  for (const level of rec.levels) {
    const box = $("rec-" + level.engagement);
    if (!box) continue;
    const best = level.actions.find((a) => a.action === level.recommended);
    const word = level.settled ? "✓ Settled" : "⚠ Not settled";
    const name = LEVEL_NAMES[level.engagement] || level.engagement;
    said[level.engagement] = `${level.recommended} ${word}`;
    if (exact) {
      // Every draw is the profile: the advice's first sentence, and why it is settled.
      box.replaceChildren(
        el("p", {}, el("strong", { class: "verdict settled", text: word }),
           `: the numbers are exact (no ranges), so the recommendation is the best follow-up, ` +
           `${level.recommended}. ${level.advice.split(". ")[0].replace(/\.$/, "")}.`));
    } else {
      box.replaceChildren(
        el("p", {}, el("strong", { class: "verdict " + (level.settled ? "settled" : "unsettled"), text: word }),
           `: ${level.recommended} is best in `,
           el("span", { class: "share", id: "share-" + level.engagement, text: shareText(best.share_optimal) }),
           ` of the drawn profiles (settled from ${shareText(level.threshold)}).`),
        el("p", { class: "advice", text: level.advice }));
    }
    if (fresh && lastSaid && lastSaid[level.engagement] !== said[level.engagement]) {
      changed.push(`${name} engagement: ${word.slice(2).toLowerCase()}, ${level.recommended}` +
                   (exact ? "" : ` best in ${shareText(best.share_optimal)} of the drawn profiles`));
    }
  }
  if (fresh) {
    if (changed.length) $("rec-status").textContent = "Recommendation now " + changed.join("; ") + ".";
    lastSaid = said;
  }
}

function barChart(level) {
  // Q* of each of the 12 actions: a bar each, the optimal ones dark and starred.
  const ns = "http://www.w3.org/2000/svg";
  const width = 340, height = 150, left = 34, bottom = 30, top = 8;
  const values = level.actions.map((a) => a.value);
  const lo = Math.min(0, ...values), hi = Math.max(0, ...values);
  const y = (v) => top + (height - top - bottom) * (hi - v) / ((hi - lo) || 1);
  const svg = document.createElementNS(ns, "svg");
  svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
  svg.setAttribute("width", width);
  svg.setAttribute("role", "img");
  svg.setAttribute("aria-label", `Q* of every follow-up at ${level.engagement} engagement: ` +
    level.actions.map((a) => `${a.label} ${a.value.toFixed(3)}${a.optimal ? " (best)" : ""}`).join(", "));
  const add = (tag, attrs, text) => {
    const node = document.createElementNS(ns, tag);
    for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
    if (text !== undefined) node.textContent = text;
    svg.append(node);
    return node;
  };
  add("line", { class: "axis", x1: left, x2: width, y1: y(0), y2: y(0) });
  add("text", { x: left - 4, y: y(hi) + 8, "text-anchor": "end" }, hi.toFixed(2));
  add("text", { x: left - 4, y: y(lo), "text-anchor": "end" }, lo.toFixed(2));
  const step = (width - left) / values.length;
  level.actions.forEach((a, i) => {
    const x = left + i * step + 2;
    const bar = add("rect", { class: "bar" + (a.optimal ? " optimal" : ""), x, width: step - 4,
                              y: Math.min(y(a.value), y(0)), height: Math.max(1, Math.abs(y(a.value) - y(0))) });
    const title = document.createElementNS(ns, "title");
    title.textContent = `${a.label}: Q* = ${a.value.toFixed(4)}${a.optimal ? " (best)" : ""}`;
    bar.append(title);
    add("text", { x: x + (step - 4) / 2, y: height - bottom + 12, "text-anchor": "middle" },
        a.label.slice(1, 4));
    add("text", { x: x + (step - 4) / 2, y: height - bottom + 23, "text-anchor": "middle" },
        a.label.slice(6, 7) + (a.optimal ? "★" : ""));
  });
  return svg;
}

// ---- save, new, train ----------------------------------------------------------------------

async function save(event) {
  event.preventDefault();
  if (!current) return;
  clearTimeout(checkTimer);
  $("save-message").textContent = "Saving…";
  const answer = await call("POST", "api/save", {
    path: current.path, text: current.text, edits, sha256: current.sha256, mtime_ns: current.mtime_ns });
  const { status, data } = answer;
  if (status === 409 && data.conflict) {
    $("conflict-text").textContent = "✕ Not saved: " + data.error;
    $("conflict").hidden = false;
    announce("Not saved: " + data.error);
    $("reload").focus();
    return;
  }
  if (!answer.ok || !data.path) {
    const said = `✕ Not saved: ${failure(answer)}. Your edits are still on the page.`;
    $("save-message").textContent = said;
    announce(said);
    return;
  }
  opened(data);
  // "validates" only from the check shown now: the server's check of the file as saved.
  const file = checked && data.validation && data.validation.files && data.validation.files[0];
  const state = file ? file.status : null;
  const said = `Saved ${data.path}` + (state === "ok" ? ": it validates." : state === "warning"
    ? ": it validates, with warnings." : state === "error"
      ? ": it has errors; pwdsim will refuse it until they are fixed."
      : "; it could not be checked (run pwdsim validate on it).");
  $("save-message").textContent = (state && state !== "error" ? "✓ " : "! ") + said;
  announce(said);
}

async function newProfile(event) {
  event.preventDefault();
  const name = $("new-name").value.trim();
  const answer = await call("POST", "api/new", { name, from: $("new-from").value });
  const data = answer.data;
  if (!answer.ok) {
    $("new-message").textContent = answer.status === 400 || answer.status === 409
      ? "✕ " + data.error : `✕ Not created: ${failure(answer)}.`;
    return;
  }
  $("new-message").textContent = `✓ Created ${data.path}`;
  $("new-name").value = "";
  opened(data);
  $("form-heading").focus();
}

async function train() {
  const answer = await call("POST", "api/train",
                            { path: current.path, text: current.text, edits });
  const data = answer.data;
  $("training").hidden = false;
  if (!answer.ok || !data.job) {
    $("train-status").textContent = `✕ Not trained: ${failure(answer)}.`;
    $("train-result").replaceChildren();
    return;
  }
  $("train").disabled = true;
  $("train-result").replaceChildren();
  $("train-status").textContent = "Training…";
  const job = data.job;
  let misses = 0;
  const poll = async () => {
    const progress = await call("GET", `api/train/${job}`);
    if (!progress.ok || !progress.data.state) {
      // One lost answer is retried; three in a row are named, and the button given back.
      if (++misses < 3 && progress.status === 0) { setTimeout(poll, 800); return; }
      $("train").disabled = false;
      $("train-status").textContent = `✕ Training: could not follow its progress: ${failure(progress)}.`;
      return;
    }
    misses = 0;
    const state = progress.data;
    const bar = $("train-progress");
    bar.max = state.total || 1;
    bar.value = state.done;
    if (state.state === "running") { setTimeout(poll, 400); return; }
    $("train").disabled = false;
    if (state.state === "failed") { $("train-status").textContent = "✕ Training failed: " + state.error; return; }
    $("train-status").textContent = `✓ Trained ${state.result.seeds} replicas of ${state.result.agent}.`;
    showTraining(state.result);
  };
  setTimeout(poll, 200);
}

async function plan() {
  // pwdsim report's page for the profile as it stands in the form, opened to print.
  const opened = window.open("", "_blank");
  const answer = await call("POST", "api/report", { path: current.path, text: current.text, edits });
  if (!answer.ok || typeof answer.data.html !== "string") {
    if (opened) opened.close();
    $("save-message").textContent = `✕ No plan: ${failure(answer)}.`;
    announce(`No plan: ${failure(answer)}.`);
    return;
  }
  const url = URL.createObjectURL(new Blob([answer.data.html], { type: "text/html" }));
  if (opened) opened.location.href = url; else window.location.href = url;
  $("save-message").textContent = "✓ The plan is open in a new tab: print it from there (one A4 page).";
}

function showTraining(result) {
  const blocks = result.levels.map((level) => {
    const learned = level.learned.map((a) =>
      el("li", { text: `[${a.rate.toFixed(1)}, ${a.difficulty[0].toUpperCase()}] ${(a.share * 100).toFixed(0)}% of replicas (training runs)` }));
    const optimal = level.optimal.map((a) => `[${a.rate.toFixed(1)}, ${a.difficulty[0].toUpperCase()}]`).join(" or ");
    const top = level.learned.length ? level.learned.reduce((a, b) => (b.share > a.share ? b : a)) : null;
    const topLabel = top ? `[${top.rate.toFixed(1)}, ${top.difficulty[0].toUpperCase()}]` : null;
    const solved = (lastSolutions || []).find((s) => s.engagement === level.engagement);
    const gap = solved && solved.gap !== null ? ` (here the best is ${solved.gap.toFixed(3)} points per question ahead of the next)` : "";
    const why = topLabel && !optimal.split(" or ").includes(topLabel)
      ? `Learned and best differ: training learns from a limited number of simulated ` +
        `conversations and keeps trying other questions, so where two follow-ups are nearly as ` +
        `good${gap} many training runs end on the nearly-as-good one; the best is computed ` +
        `exactly from the numbers.`
      : "Learned and best agree: most training runs found the exactly computed best follow-up.";
    return el("div", { class: "trained", id: "trained-" + level.engagement },
              el("h4", { text: `${LEVEL_NAMES[level.engagement] || "Sessions"}${LEVEL_NAMES[level.engagement] ? " engagement" : ""}: learned policy (best ${optimal})` }),
              el("ul", {}, ...learned),
              el("p", { class: "hint why", text: why }),
              // A session's return is a whole session's: the first turn's Q* is no reference.
              curve(level.curves.average_return, "average return per epoch",
                    LEVEL_NAMES[level.engagement] ? level.optimal[0].value : null),
              curve(level.curves.correct_policy, "share of replicas with the best policy", 1));
  });
  $("train-result").replaceChildren(...blocks);
}

function curve(data, title, reference) {
  // The mean over replicas per epoch with its 95% band; a dashed line at the optimum.
  const ns = "http://www.w3.org/2000/svg";
  const width = 340, height = 110, left = 34, bottom = 18, top = 14;
  const mean = data.mean.map((v) => v ?? 0);
  const low = data.low.map((v, i) => v ?? mean[i]);
  const high = data.high.map((v, i) => v ?? mean[i]);
  const refs = reference === null ? [] : [reference];
  const lo = Math.min(...low, ...refs), hi = Math.max(...high, ...refs);
  const x = (i) => left + (width - left - 4) * i / Math.max(1, mean.length - 1);
  const y = (v) => top + (height - top - bottom) * (hi - v) / ((hi - lo) || 1);
  const svg = document.createElementNS(ns, "svg");
  svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
  svg.setAttribute("width", width);
  svg.setAttribute("role", "img");
  svg.setAttribute("aria-label", `${title}: from ${mean[0].toFixed(3)} at epoch 1 to ` +
    `${mean[mean.length - 1].toFixed(3)} at epoch ${mean.length}` +
    (reference === null ? "" : `; the best is ${reference.toFixed(3)}`));
  const add = (tag, attrs, text) => {
    const node = document.createElementNS(ns, tag);
    for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
    if (text !== undefined) node.textContent = text;
    svg.append(node);
  };
  const band = high.map((v, i) => `${x(i)},${y(v)}`).concat(
    low.map((v, i) => `${x(i)},${y(v)}`).reverse()).join(" ");
  add("text", { x: left, y: 10 }, title);
  add("polygon", { class: "band", points: band });
  if (reference !== null) add("line", { class: "ref", x1: left, x2: width - 4, y1: y(reference), y2: y(reference) });
  add("polyline", { class: "line", points: mean.map((v, i) => `${x(i)},${y(v)}`).join(" ") });
  add("line", { class: "axis", x1: left, x2: left, y1: top, y2: height - bottom });
  add("text", { x: left - 4, y: y(hi) + 8, "text-anchor": "end" }, hi.toFixed(2));
  add("text", { x: left - 4, y: y(lo), "text-anchor": "end" }, lo.toFixed(2));
  add("text", { x: width - 4, y: height - 4, "text-anchor": "end" }, `epoch ${mean.length}`);
  return svg;
}

// ---- start -------------------------------------------------------------------------------

$("profile-form").addEventListener("submit", save);
$("profile-form").addEventListener("keydown", (event) => {
  // Enter in a field moves to the next one (the next cell of the table), as in a
  // spreadsheet; it never saves. Save is the button, or Ctrl+S.
  if (event.key !== "Enter" || event.ctrlKey || event.metaKey || event.altKey) return;
  const target = event.target;
  if (!(target instanceof HTMLInputElement || target instanceof HTMLSelectElement)) return;
  event.preventDefault();
  const fields = [...$("profile-form").querySelectorAll("input[data-key], select[data-key], textarea[data-key]")]
    .filter((f) => !f.disabled && f.offsetParent !== null);
  const next = fields[fields.indexOf(target) + (event.shiftKey ? -1 : 1)];
  if (next) { next.focus(); if (next.select) next.select(); }
});
$("new-form").addEventListener("submit", newProfile);
$("train").addEventListener("click", train);
$("plan").addEventListener("click", plan);
$("reload").addEventListener("click", () => { edits = {}; openProfile(current.path); });
document.addEventListener("keydown", (event) => {
  if ((event.ctrlKey || event.metaKey) && event.key === "s" && current) save(event);
});
loadList().then(() => { if (CONFIG.initial) openProfile(CONFIG.initial); });
