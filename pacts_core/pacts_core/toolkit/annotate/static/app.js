// The annotation page: plain DOM and canvas, no build step. The server owns the keyframes and
// saves every change; the page renders what each request returns.
"use strict";

const ROW = 20; // px per timeline row, the same as .atoms div in app.css
const COLORS = ["#1e88e5", "#43a047", "#fb8c00", "#8e24aa", "#00897b", "#e53935", "#6d4c41", "#3949ab"];
const $ = (id) => document.getElementById(id);

const S = {
  summary: null, episode: 0, view: null, channels: null, layout: null, sheets: [],
  frame: 0, atom: 0, playing: false, labels: null, oracle: null,
  timelineBase: null, plotsBase: null,
};
window.pactsTiming = { firstPaint: null, steps: [] };

// --- server -------------------------------------------------------------------------------

async function api(path, body) {
  const options = body === undefined ? {} : {
    method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
  };
  const response = await fetch(path, options);
  const data = await response.json().catch(() => ({ error: `${response.status} ${response.statusText}` }));
  if (!response.ok) {
    showError(data.error || `${response.status} ${response.statusText}`);
    throw new Error(data.error);
  }
  return data;
}

function showError(message) {
  const banner = $("error");
  banner.textContent = message;
  banner.hidden = !message;
}

function saved() {
  showError("");
  $("status").textContent = `saved ${new Date().toLocaleTimeString()} to ${S.summary.keyframes_path}`;
}

// --- episodes -----------------------------------------------------------------------------

function renderEpisodeList() {
  const list = $("episodes");
  list.replaceChildren(...S.summary.episodes.map((e) => {
    const item = document.createElement("li");
    item.dataset.episode = e.index;
    item.className = `${e.state}${e.index === S.episode ? " current" : ""}`;
    item.innerHTML = `<span>#${e.index} <small>${e.length} fr</small></span><span class="state">${e.state}</span>`;
    item.onclick = () => openEpisode(e.index);
    return item;
  }));
}

async function openEpisode(index) {
  if (index < 0 || index >= S.summary.episodes.length) return;
  stop();
  S.episode = index;
  const key = S.summary.video_keys[0];
  const base = `/api/episodes/${index}`;
  const [view, channels, layout] = await Promise.all([
    api(base), api(`${base}/channels`), key ? api(`${base}/video/${key}`) : null,
  ]);
  S.channels = channels;
  S.layout = layout;
  S.sheets = layout ? Array.from({ length: layout.sheets }, () => null) : [];
  S.frame = Math.min(S.frame, view.length - 1);
  S.view = view;
  renderPlotsBase();
  applyView(view);
  if (layout) return loadSheets(index, key, Math.floor(S.frame / layout.per_sheet));
}

function loadSheet(index, key, s) {
  return new Promise((resolve) => {
    const image = new Image();
    image.onload = () => {
      if (S.episode === index) {
        S.sheets[s] = image;
        if (Math.floor(S.frame / S.layout.per_sheet) === s) drawFrame();
      }
      resolve();
    };
    image.onerror = () => { showError(`could not load frames (sheet ${s}) of episode ${index}`); resolve(); };
    image.src = `/api/episodes/${index}/video/${key}/sheet/${s}.jpg`;
  });
}

function loadSheets(index, key, first) {
  // The sheet with the current frame first, then the others one at a time (the server decodes
  // each on request; all at once would delay the first). Resolves once the first is drawn.
  const shown = loadSheet(index, key, first);
  shown.then(async () => {
    for (const s of S.sheets.keys()) {
      if (S.episode !== index) return;
      if (!S.sheets[s]) await loadSheet(index, key, s);
    }
  });
  return shown;
}

function applyView(view) {
  S.view = view;
  const atoms = S.summary.atoms.length;
  S.labels = expand(view.labels, view.length);
  S.oracle = view.oracle ? expand(view.oracle, view.length) : null;
  const entry = S.summary.episodes[view.episode];
  entry.state = view.state;
  renderEpisodeList();
  $("toggle-checked").textContent = view.state === "checked" ? "Unmark checked" : "Mark checked";
  $("frame-input").max = view.length - 1;
  $("frame-count").textContent = `/ ${view.length - 1}`;
  const error = $("segment-error");
  error.textContent = view.segment_error || "";
  error.hidden = !view.segment_error;
  $("take-oracle").disabled = !S.summary.oracle;
  renderTimelineBase(atoms);
  renderKeyframeList();
  setFrame(S.frame);
}

function expand(runs, length) {
  return runs.map((atomRuns) => {
    const column = new Uint8Array(length);
    for (const [start, stop] of atomRuns) column.fill(1, start, stop);
    return column;
  });
}

function renderKeyframeList() {
  const list = $("keyframe-list");
  list.replaceChildren(...S.view.keyframes.map((k) => {
    const item = document.createElement("li");
    item.dataset.frame = k.frame;
    item.textContent = `${k.frame}: ` + Object.entries(k.set).map(([a, v]) => `${a}=${v}`).join(" ");
    item.onclick = () => setFrame(k.frame);
    return item;
  }));
}

// --- drawing ------------------------------------------------------------------------------

function sizeCanvas(canvas, height) {
  canvas.width = Math.max(200, canvas.clientWidth || canvas.parentElement.clientWidth - 200);
  canvas.height = height;
  canvas.style.height = `${height}px`;
}

function xOf(frame, width) { return (frame / S.view.length) * width; }

function renderTimelineBase(atoms) {
  const canvas = $("timeline");
  sizeCanvas(canvas, ROW * (atoms + 1));
  const base = document.createElement("canvas");
  base.width = canvas.width; base.height = canvas.height;
  const g = base.getContext("2d");
  const w = base.width, n = S.view.length;
  g.fillStyle = "#fff"; g.fillRect(0, 0, w, base.height);
  S.view.segments.forEach((s, i) => {
    const x0 = xOf(s.start, w), x1 = xOf(s.end + 1, w);
    g.fillStyle = COLORS[S.summary.skills.indexOf(s.skill) % COLORS.length];
    g.fillRect(x0, 2, x1 - x0, ROW - 4);
    if (s.interruption !== null) {
      g.fillStyle = "rgba(0,0,0,0.35)";
      g.fillRect(xOf(s.interruption, w), 2, x1 - xOf(s.interruption, w), ROW - 4);
    }
    g.fillStyle = "#fff"; g.font = "11px sans-serif";
    g.fillText(s.skill, x0 + 3, ROW - 6, Math.max(0, x1 - x0 - 4));
  });
  for (let j = 0; j < atoms; j++) {
    const y = ROW * (j + 1);
    g.fillStyle = j % 2 ? "#f7f7f7" : "#fff"; g.fillRect(0, y, w, ROW);
    g.fillStyle = "#1565c0";
    for (const [a, b] of S.view.labels[j]) g.fillRect(xOf(a, w), y + 2, xOf(b, w) - xOf(a, w), 11);
    if (S.oracle) { // the oracle under each row: grey where true, red where the labels differ
      for (let f = 0; f < n; f++) {
        const differs = S.oracle[j][f] !== S.labels[j][f];
        if (!S.oracle[j][f] && !differs) continue;
        g.fillStyle = differs ? "#e53935" : "#9e9e9e";
        g.fillRect(xOf(f, w), y + 14, Math.max(1, xOf(f + 1, w) - xOf(f, w)), 4);
      }
    }
  }
  for (const k of S.view.keyframes) {
    for (const [atom, value] of Object.entries(k.set)) {
      const j = S.summary.atoms.indexOf(atom), x = xOf(k.frame, w), y = ROW * (j + 1) + 1;
      g.beginPath(); g.moveTo(x - 5, y); g.lineTo(x + 5, y); g.lineTo(x, y + 9); g.closePath();
      g.fillStyle = value ? "#ffca28" : "#fff"; g.strokeStyle = "#212121";
      g.fill(); g.stroke();
    }
  }
  S.timelineBase = base;
}

function renderPlotsBase() {
  const canvas = $("plots");
  const features = Object.entries(S.channels);
  const band = 90;
  sizeCanvas(canvas, Math.max(1, features.length) * band);
  const base = document.createElement("canvas");
  base.width = canvas.width; base.height = canvas.height;
  const g = base.getContext("2d");
  g.fillStyle = "#fff"; g.fillRect(0, 0, base.width, base.height);
  features.forEach(([name, feature], i) => {
    const top = i * band + 14, h = band - 20;
    g.fillStyle = "#333"; g.font = "11px sans-serif";
    g.fillText(name, 2, i * band + 11);
    let legend = g.measureText(name).width + 12;
    feature.values.forEach((values, c) => {
      const finite = values.filter((v) => v !== null);
      const lo = Math.min(...finite), hi = Math.max(...finite), span = hi - lo || 1;
      g.strokeStyle = COLORS[c % COLORS.length]; g.lineWidth = 1; g.beginPath();
      values.forEach((v, f) => {
        if (v === null) return;
        const x = xOf(f, base.width), y = top + h - ((v - lo) / span) * h;
        if (f === 0) g.moveTo(x, y); else g.lineTo(x, y);
      });
      g.stroke();
      g.fillStyle = COLORS[c % COLORS.length];
      g.fillText(feature.names[c], legend, i * band + 11);
      legend += g.measureText(feature.names[c]).width + 10;
    });
  });
  S.plotsBase = base;
}

function drawCursor(canvas, base) {
  if (!base) return;
  const g = canvas.getContext("2d");
  g.drawImage(base, 0, 0);
  const x = xOf(S.frame + 0.5, canvas.width);
  g.strokeStyle = "#d50000"; g.lineWidth = 1;
  g.beginPath(); g.moveTo(x, 0); g.lineTo(x, canvas.height); g.stroke();
}

function drawFrame() {
  const canvas = $("frame"), g = canvas.getContext("2d");
  const L = S.layout;
  if (!L) { g.fillStyle = "#ccc"; g.fillRect(0, 0, canvas.width, canvas.height); return; }
  const sheet = S.sheets[Math.floor(S.frame / L.per_sheet)];
  if (!sheet) { g.fillStyle = "#ccc"; g.fillRect(0, 0, canvas.width, canvas.height); return; }
  const i = S.frame % L.per_sheet, col = i % L.columns, row = Math.floor(i / L.columns);
  if (canvas.width !== L.width || canvas.height !== L.height) {
    canvas.width = L.width; canvas.height = L.height;
    const scale = Math.max(1, Math.floor(288 / Math.max(L.width, L.height)));
    canvas.style.width = `${L.width * scale}px`; canvas.style.height = `${L.height * scale}px`;
  }
  g.drawImage(sheet, col * L.width, row * L.height, L.width, L.height, 0, 0, L.width, L.height);
}

function renderAtomValues() {
  const atoms = $("atoms");
  if (atoms.children.length !== S.summary.atoms.length + 1) {
    const header = document.createElement("div");
    header.textContent = "skills";
    atoms.replaceChildren(header, ...S.summary.atoms.map((atom, j) => {
      const row = document.createElement("div");
      row.className = "atom"; row.dataset.atom = atom; row.title = atom;
      row.innerHTML = `<span class="value"></span>${atom}`;
      row.onclick = () => selectAtom(j);
      return row;
    }));
  }
  S.summary.atoms.forEach((_, j) => {
    const row = atoms.children[j + 1];
    row.classList.toggle("selected", j === S.atom);
    row.firstChild.textContent = S.labels[j][S.frame] ? "\u25cf" : "\u25cb";
  });
}

function setFrame(frame) {
  const started = performance.now();
  if (!S.view) return;
  S.frame = Math.max(0, Math.min(S.view.length - 1, frame | 0));
  drawFrame();
  drawCursor($("timeline"), S.timelineBase);
  drawCursor($("plots"), S.plotsBase);
  renderAtomValues();
  $("frame-input").value = S.frame;
  for (const item of $("keyframe-list").children) {
    item.classList.toggle("here", Number(item.dataset.frame) === S.frame);
  }
  window.pactsTiming.steps.push(performance.now() - started);
  if (window.pactsTiming.steps.length > 1000) window.pactsTiming.steps.shift();
}

function selectAtom(j) {
  S.atom = (j + S.summary.atoms.length) % S.summary.atoms.length;
  renderAtomValues();
}

// --- editing ------------------------------------------------------------------------------

async function edit(path, body) {
  const view = await api(`/api/episodes/${S.episode}/${path}`, body);
  applyView(view);
  saved();
}

const setAtom = (value) => edit("atoms", { frame: S.frame, atom: S.summary.atoms[S.atom], value });

async function undo() {
  const result = await api("/api/undo", {});
  if (result.episode === null) { $("status").textContent = "nothing to undo"; return; }
  if (result.episode !== S.episode) {
    S.summary.episodes[result.episode].state = result.view.state;
    await openEpisode(result.episode);
  } else {
    applyView(result.view);
  }
  saved();
}

function jumpChange(direction) {
  const changes = S.view.changes;
  const target = direction > 0
    ? changes.find((f) => f > S.frame)
    : [...changes].reverse().find((f) => f < S.frame);
  if (target !== undefined) setFrame(target);
}

async function exportSegments() {
  await api("/api/export", {});
  $("export-state").hidden = false;
  const poll = async () => {
    const p = await api("/api/export");
    $("export-progress").max = Math.max(1, p.total);
    $("export-progress").value = p.done;
    $("export-message").textContent = p.state === "running"
      ? `${p.stage} ${p.done}/${p.total}` : `${p.state}: ${p.message}`;
    if (p.state === "running") setTimeout(poll, 250);
    else if (p.state === "failed") showError(`export failed: ${p.message}`);
  };
  poll();
}

// --- playback and keys --------------------------------------------------------------------

function play() {
  if (S.playing) { stop(); return; }
  S.playing = true; $("play").textContent = "\u23f8";
  let last = performance.now(), carry = 0;
  const tick = (now) => {
    if (!S.playing) return;
    carry += ((now - last) / 1000) * S.summary.fps; last = now;
    if (carry >= 1) {
      const steps = Math.floor(carry); carry -= steps;
      if (S.frame + steps >= S.view.length) { setFrame(S.view.length - 1); stop(); return; }
      setFrame(S.frame + steps);
    }
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}

function stop() { S.playing = false; $("play").textContent = "\u25b6"; }

const KEYS = {
  ArrowRight: (e) => setFrame(S.frame + (e.shiftKey ? 10 : 1)),
  ArrowLeft: (e) => setFrame(S.frame - (e.shiftKey ? 10 : 1)),
  Home: () => setFrame(0),
  End: () => setFrame(S.view.length - 1),
  "]": () => jumpChange(1),
  "[": () => jumpChange(-1),
  ArrowUp: () => selectAtom(S.atom - 1),
  ArrowDown: () => selectAtom(S.atom + 1),
  t: () => setAtom(true),
  f: () => setAtom(false),
  x: () => setAtom(null),
  Delete: () => setAtom(null),
  u: () => undo(),
  " ": () => play(),
  g: () => { $("frame-input").focus(); $("frame-input").select(); },
  o: () => edit("oracle", {}),
  c: () => edit("checked", { checked: S.view.state !== "checked" }),
  n: () => openEpisode(S.episode + 1),
  p: () => openEpisode(S.episode - 1),
};

document.addEventListener("keydown", (e) => {
  if (!S.view || e.target.tagName === "INPUT") return;
  if ((e.ctrlKey || e.metaKey) && e.key === "z") { e.preventDefault(); undo(); return; }
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  const action = KEYS[e.key];
  if (!action) return;
  e.preventDefault();
  Promise.resolve(action(e)).catch(() => {}); // failures are already on the error banner
});

function wire() {
  $("play").onclick = play;
  $("step-back").onclick = () => setFrame(S.frame - 1);
  $("step-forward").onclick = () => setFrame(S.frame + 1);
  $("prev-change").onclick = () => jumpChange(-1);
  $("next-change").onclick = () => jumpChange(1);
  $("take-oracle").onclick = () => edit("oracle", {}).catch(() => {});
  $("toggle-checked").onclick = () => edit("checked", { checked: S.view.state !== "checked" }).catch(() => {});
  $("undo").onclick = () => undo().catch(() => {});
  $("export").onclick = () => exportSegments().catch(() => {});
  $("frame-input").addEventListener("keydown", (e) => {
    if (e.key === "Enter") { setFrame(Number(e.target.value)); e.target.blur(); }
    if (e.key === "Escape") e.target.blur();
  });
  $("timeline").addEventListener("click", (e) => {
    const canvas = e.currentTarget, rect = canvas.getBoundingClientRect();
    setFrame(Math.floor(((e.clientX - rect.left) / rect.width) * S.view.length));
    const row = Math.floor((e.clientY - rect.top) / ROW) - 1;
    if (row >= 0) selectAtom(row);
  });
  window.addEventListener("resize", () => { if (S.view) { applyView(S.view); renderPlotsBase(); setFrame(S.frame); } });
}

async function main() {
  wire();
  try {
    S.summary = await api("/api/session");
  } catch (error) {
    document.body.dataset.ready = "error";
    return;
  }
  $("dataset").textContent = S.summary.dataset;
  $("domain").textContent = `domain ${S.summary.domain}, ${S.summary.atoms.length} atoms`;
  $("export").disabled = !S.summary.export_to;
  $("export").title = S.summary.export_to
    ? `segment the labelled episodes into ${S.summary.export_to}`
    : "start pacts annotate with --output-dir DIR to export";
  const first = S.summary.episodes.find((e) => e.state !== "checked") || S.summary.episodes[0];
  await openEpisode(first ? first.index : 0);
  window.pactsTiming.firstPaint = performance.now();
  document.body.dataset.ready = "1";
}

main();
