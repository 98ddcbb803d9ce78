// Granary's web page: studies, jobs, results, measured data and diagnoses, all read from the
// JSON API (server/API.md). Everything the server sends is put into the page with textContent
// or as attributes of elements built here, never parsed as HTML: study names, case names and
// error messages are user data.
"use strict";

const TOKEN_KEY = "granary.token";
const POLL_ACTIVE_MS = 2000;   // while something runs
const POLL_IDLE_MS = 10000;    // once everything in view is finished
const SVG_NS = "http://www.w3.org/2000/svg";
const COLOURS = ["#2f6fd6", "#d6542f", "#1f8a4c", "#8e44ad", "#b7791f", "#16a3a3", "#c2185b", "#5d6d7e"];

// ------------------------------------------------------------------------------------- DOM

// el("td", {class: "num"}, "text", child...): strings become text nodes, never markup.
function el(tag, attrs, ...children) {
  const node = document.createElement(tag);
  setAttrs(node, attrs);
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return node;
}
function svg(tag, attrs, ...children) {
  const node = document.createElementNS(SVG_NS, tag);
  setAttrs(node, attrs);
  for (const c of children.flat()) {
    if (c === null || c === undefined) continue;
    node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return node;
}
function setAttrs(node, attrs) {
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === null || v === undefined || v === false) continue;
    if (k.startsWith("on") && typeof v === "function") node.addEventListener(k.slice(2), v);
    else node.setAttribute(k, v === true ? "" : String(v));
  }
}
function replace(node, ...children) {
  node.replaceChildren();
  for (const c of children.flat()) if (c !== null && c !== undefined) node.append(c instanceof Node ? c : String(c));
}

function fmt(v, digits = 3) {
  if (v === null || v === undefined || Number.isNaN(v)) return "–";
  if (typeof v !== "number") return String(v);
  if (v !== 0 && (Math.abs(v) < 1e-3 || Math.abs(v) >= 1e5)) return v.toExponential(digits - 1);
  return Number(v.toPrecision(digits)).toString();
}
function fmtStat(s, digits = 3) {
  if (!s || !s.n) return "–";
  return s.n >= 2 ? `${fmt(s.mean, digits)} ± ${fmt(s.spread, 2)}` : fmt(s.mean, digits);
}
function fmtDuration(s) {
  if (s === null || s === undefined) return "–";
  if (s < 60) return `${Math.round(s)} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`;
  return `${Math.floor(s / 3600)} h ${Math.round((s % 3600) / 60)} min`;
}
function when(iso) { return iso ? iso.replace("T", " ").replace(/\.\d+Z$/, " UTC") : "–"; }
function badge(state) { return el("span", {class: `badge ${state}`}, state); }
function progressBar(fraction, big) {
  const f = Math.max(0, Math.min(1, fraction || 0));
  const bar = el("span");
  bar.style.width = `${(f * 100).toFixed(1)}%`;   // CSSOM, allowed by the page's CSP
  return el("span", {class: big ? "progress big" : "progress", role: "progressbar",
                     "aria-valuenow": Math.round(f * 100), "aria-valuemin": 0, "aria-valuemax": 100}, bar);
}
function fact(label, ...value) { return el("div", {}, el("span", {}, label), ...value); }
function showMessage(text, bad) {
  const box = document.getElementById("message");
  box.textContent = text;
  box.className = bad ? "message bad" : "message";
  box.hidden = false;
  clearTimeout(showMessage.timer);
  showMessage.timer = setTimeout(() => { box.hidden = true; }, 6000);
}

// ------------------------------------------------------------------------------------- API

class ApiError extends Error {
  constructor(status, field, reason) {
    super(field ? `${field}: ${reason}` : reason);
    this.status = status; this.field = field; this.reason = reason;
  }
}

// Asks for the token once per tab (sessionStorage); resolves to it, or null when cancelled.
function askToken(why) {
  const dialog = document.getElementById("token-dialog");
  const input = document.getElementById("token-input");
  document.getElementById("token-why").textContent = why;
  input.value = "";
  return new Promise((resolve) => {
    const done = (value) => {
      ok.removeEventListener("click", onOk); cancel.removeEventListener("click", onCancel);
      input.removeEventListener("keydown", onKey); dialog.removeEventListener("cancel", onCancel);
      dialog.close();
      if (value) sessionStorage.setItem(TOKEN_KEY, value);
      updateTokenState();
      resolve(value || null);
    };
    const ok = document.getElementById("token-ok"), cancel = document.getElementById("token-cancel");
    const onOk = () => done(input.value.trim());
    const onCancel = (e) => { if (e) e.preventDefault(); done(null); };
    const onKey = (e) => { if (e.key === "Enter") onOk(); };
    ok.addEventListener("click", onOk); cancel.addEventListener("click", onCancel);
    input.addEventListener("keydown", onKey); dialog.addEventListener("cancel", onCancel);
    dialog.showModal();
    input.focus();
  });
}
function updateTokenState() {
  const has = !!sessionStorage.getItem(TOKEN_KEY);
  document.getElementById("token-state").textContent = has ? "token set for this tab" : "read-only (no token)";
  document.getElementById("forget-token").hidden = !has;
}

// One request. Writes need the token: it is asked for before the first one, and again when the
// server refuses it (401). Reads go without it unless the server asks (reads from another machine).
async function api(method, path, {body, contentType, text} = {}) {
  const write = method !== "GET";
  if (write && !sessionStorage.getItem(TOKEN_KEY)) {
    if (!(await askToken("This action changes the queue; it needs the server's token (GRANARY_TOKEN). " +
                         "It is kept for this tab only.")))
      throw new ApiError(401, "Authorization", "no token given; nothing was changed");
  }
  for (let attempt = 0; ; ++attempt) {
    const headers = {};
    const token = sessionStorage.getItem(TOKEN_KEY);
    if (token) headers["Authorization"] = `Bearer ${token}`;
    if (contentType) headers["Content-Type"] = contentType;
    const res = await fetch(path, {method, headers, body: write ? (body ?? "") : undefined, cache: "no-store"});
    if (res.status === 401 && attempt === 0) {
      sessionStorage.removeItem(TOKEN_KEY);
      const why = token ? "The server refused the token; give the right one." :
                          "The server needs its token (GRANARY_TOKEN) to show this from another machine.";
      if (await askToken(why)) continue;
    }
    const raw = await res.text();
    if (!res.ok) {
      let field = "", reason = `HTTP ${res.status}`;
      try { const e = JSON.parse(raw).error; field = e.field; reason = e.reason; } catch (_) { /* not JSON */ }
      throw new ApiError(res.status, field, reason);
    }
    return text ? raw : JSON.parse(raw);
  }
}

// ------------------------------------------------------------------------------------- plots

// A line/marker chart drawn as SVG. series: [{label, x: [], y: [], markers?, dashed?, colour?}].
function chart({title, xLabel, yLabel, series, width = 480, height = 300, xMin, xMax, yMin, yMax, zeroLine,
                band}) {
  const rows = Math.ceil(series.reduce((n, s) => n + 26 + 6.2 * String(s.label).length, 0) / (width - 72));
  const m = {left: 58, right: 14, top: 30 + 13 * rows, bottom: 42};
  const pts = series.flatMap((s) => s.x.map((x, i) => [x, s.y[i]])).filter(([x, y]) => isFinite(x) && isFinite(y) &&
                                                                                       x !== null && y !== null);
  const xs = pts.map((p) => p[0]), ys = pts.map((p) => p[1]);
  let x0 = xMin ?? Math.min(...xs), x1 = xMax ?? Math.max(...xs);
  let y0 = yMin ?? Math.min(...ys), y1 = yMax ?? Math.max(...ys);
  if (!pts.length) { x0 = 0; x1 = 1; y0 = 0; y1 = 1; }
  if (zeroLine) { y0 = Math.min(y0, 0); y1 = Math.max(y1, 0); }
  if (x1 === x0) { x1 = x0 + 1; }
  if (y1 === y0) { y0 -= 0.5; y1 += 0.5; }
  // A margin where the data set the range, so points at its ends are not drawn on an axis.
  const pad = (y1 - y0) * 0.05; if (yMin === undefined) y0 -= pad; if (yMax === undefined) y1 += pad;
  const xpad = (x1 - x0) * 0.03; if (xMin === undefined) x0 -= xpad; if (xMax === undefined) x1 += xpad;
  const W = width - m.left - m.right, H = height - m.top - m.bottom;
  const px = (x) => m.left + ((x - x0) / (x1 - x0)) * W;
  const py = (y) => m.top + H - ((y - y0) / (y1 - y0)) * H;
  const root = svg("svg", {class: "chart", viewBox: `0 0 ${width} ${height}`, width, height, role: "img",
                           "aria-label": title, "data-points": pts.length});
  root.append(svg("rect", {x: 0, y: 0, width, height, fill: "#fff"}));
  root.append(svg("text", {class: "title", x: m.left, y: 16}, title));
  for (const t of ticks(x0, x1)) {
    root.append(svg("line", {class: "grid", x1: px(t), x2: px(t), y1: m.top, y2: m.top + H}));
    root.append(svg("text", {x: px(t), y: m.top + H + 14, "text-anchor": "middle"}, fmt(t, 3)));
  }
  for (const t of ticks(y0, y1)) {
    root.append(svg("line", {class: "grid", x1: m.left, x2: m.left + W, y1: py(t), y2: py(t)}));
    root.append(svg("text", {x: m.left - 6, y: py(t) + 4, "text-anchor": "end"}, fmt(t, 3)));
  }
  if (band) root.append(svg("rect", {x: px(band[0]), y: m.top, width: Math.max(0, px(band[1]) - px(band[0])),
                                     height: H, fill: "#2f6fd6", "fill-opacity": 0.07}));
  if (zeroLine) root.append(svg("line", {class: "axis", x1: m.left, x2: m.left + W, y1: py(0), y2: py(0),
                                         "stroke-dasharray": "3 3"}));
  root.append(svg("line", {class: "axis", x1: m.left, x2: m.left + W, y1: m.top + H, y2: m.top + H}));
  root.append(svg("line", {class: "axis", x1: m.left, x2: m.left, y1: m.top, y2: m.top + H}));
  root.append(svg("text", {x: m.left + W / 2, y: height - 8, "text-anchor": "middle"}, xLabel));
  root.append(svg("text", {x: 14, y: m.top + H / 2, "text-anchor": "middle",
                           transform: `rotate(-90 14 ${m.top + H / 2})`}, yLabel));
  series.forEach((s, k) => {
    const colour = s.colour || COLOURS[k % COLOURS.length];
    const p = s.x.map((x, i) => [x, s.y[i]]).filter(([x, y]) => x !== null && y !== null && isFinite(x) && isFinite(y));
    const g = svg("g", {"data-series": s.label});
    if (!s.markers && p.length)
      g.append(svg("polyline", {points: p.map(([x, y]) => `${px(x).toFixed(1)},${py(y).toFixed(1)}`).join(" "),
                                fill: "none", stroke: colour, "stroke-width": 1.8,
                                "stroke-dasharray": s.dashed ? "5 4" : null}));
    if (s.markers)
      for (const [x, y] of p) g.append(svg("circle", {cx: px(x).toFixed(1), cy: py(y).toFixed(1), r: 3.2, fill: colour}));
    root.append(g);
  });
  // Legend: one row under the title, wrapping; kept off the data.
  let lx = m.left, ly = 32;
  series.forEach((s, k) => {
    const colour = s.colour || COLOURS[k % COLOURS.length];
    const w = 18 + 6.2 * String(s.label).length;
    if (lx + w > width - m.right) { lx = m.left; ly += 13; }
    root.append(svg("rect", {x: lx, y: ly - (s.markers ? 7 : 5), width: 10, height: s.markers ? 7 : 3, fill: colour}));
    root.append(svg("text", {x: lx + 13, y: ly}, s.label));
    lx += w + 8;
  });
  return root;
}
function ticks(a, b) {
  const span = b - a, step0 = span / 5, mag = Math.pow(10, Math.floor(Math.log10(step0)));
  const step = [1, 2, 5, 10].map((f) => f * mag).find((s) => span / s <= 6) || mag * 10;
  const out = [];
  for (let t = Math.ceil(a / step) * step; t <= b + step * 1e-9; t += step) out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  return out;
}
// A small curve without axes, for a table cell.
function sparkline(points, label) {
  const w = 120, h = 32;
  const root = svg("svg", {class: "spark", viewBox: `0 0 ${w} ${h}`, role: "img", "aria-label": label,
                           "data-points": points.length});
  if (!points.length) return root;
  const xs = points.map((p) => p[0]), ys = points.map((p) => p[1]);
  const x0 = Math.min(...xs), x1 = Math.max(...xs) || 1, y0 = Math.min(...ys, 1), y1 = Math.max(...ys, 1);
  const px = (x) => 2 + ((x - x0) / ((x1 - x0) || 1)) * (w - 4), py = (y) => h - 2 - ((y - y0) / ((y1 - y0) || 1)) * (h - 4);
  root.append(svg("line", {x1: 0, x2: w, y1: py(1), y2: py(1), stroke: "#cbd2de", "stroke-dasharray": "2 2"}));
  root.append(svg("polyline", {points: points.map(([x, y]) => `${px(x).toFixed(1)},${py(y).toFixed(1)}`).join(" "),
                               fill: "none", stroke: COLOURS[0], "stroke-width": 1.5}));
  return root;
}
// A server-drawn SVG plot, fetched through api() (so a token goes with it when one is needed)
// and shown as an image: an <img> never runs what the file contains.
async function serverPlot(path, caption) {
  const fig = el("figure", {"data-plot": path}, el("figcaption", {}, caption));
  try {
    const text = await api("GET", path, {text: true});
    const url = URL.createObjectURL(new Blob([text], {type: "image/svg+xml"}));
    fig.append(el("img", {src: url, alt: caption}));
  } catch (e) {
    fig.append(el("div", {class: "muted"}, e.reason || e.message));
  }
  return fig;
}

// ------------------------------------------------------------------------------------- views

const view = {timer: null, refresh: null, token: 0};

function schedule(active) {
  clearTimeout(view.timer);
  const mine = view.token;
  view.timer = setTimeout(async () => {
    if (mine !== view.token || !view.refresh) return;
    try { schedule(await view.refresh()); } catch (e) { schedule(true); }
  }, active ? POLL_ACTIVE_MS : POLL_IDLE_MS);
}
async function route() {
  view.token += 1; view.refresh = null; clearTimeout(view.timer);
  const main = document.getElementById("main");
  const hash = location.hash.replace(/^#/, "") || "/";
  let m;
  try {
    if ((m = hash.match(/^\/study\/(\d+)$/))) await studyView(main, Number(m[1]));
    else if ((m = hash.match(/^\/job\/(\d+)$/))) await jobView(main, Number(m[1]));
    else if ((m = hash.match(/^\/diagnosis\/(\d+)$/))) await diagnosisView(main, Number(m[1]));
    else await studiesView(main);
  } catch (e) {
    replace(main, el("div", {class: "card"}, el("h1", {}, "Cannot show this page"),
                     el("div", {class: "error-box"}, e.field ? `${e.field}: ${e.reason}` : e.message)));
  }
}
function finished(state) { return state === "done" || state === "failed" || state === "cancelled"; }
function link(href, text) { return el("a", {href}, text); }

// ---- the studies

async function studiesView(main) {
  const body = el("tbody");
  replace(main, el("h1", {}, "Studies"),
          el("div", {class: "card"}, el("div", {class: "table-scroll"},
             el("table", {id: "studies"},
                el("thead", {}, el("tr", {}, ["Study", "Name", "State", "Progress", "Jobs done", "Running",
                                              "Queued", "Failed", "ETA", "Submitted"].map(
                                              (h, i) => el("th", {class: i >= 4 && i <= 8 ? "num" : null}, h)))),
                body))));
  const refresh = async () => {
    const list = (await api("GET", "/api/studies")).studies;
    replace(body, list.length ? list.slice().reverse().map((s) =>
      el("tr", {"data-study": s.id},
         el("td", {}, link(`#/study/${s.id}`, `#${s.id}`)),
         el("td", {}, link(`#/study/${s.id}`, s.name)),
         el("td", {}, badge(s.state)),
         el("td", {}, progressBar(s.progress), " ", el("span", {class: "pct"}, `${Math.round(s.progress * 100)} %`)),
         el("td", {class: "num"}, `${s.counts.done} / ${s.jobs_total}`),
         el("td", {class: "num"}, s.counts.running),
         el("td", {class: "num"}, s.counts.queued),
         el("td", {class: "num"}, s.counts.failed),
         el("td", {class: "num eta"}, fmtDuration(s.eta_s)),
         el("td", {class: "muted"}, when(s.submitted_at)))) :
      el("tr", {}, el("td", {colspan: 10, class: "muted"}, "No studies yet: submit one with `granary submit FILE`.")));
    return list.some((s) => !finished(s.state));
  };
  view.refresh = refresh;
  schedule(await refresh());
}

// ---- one study

async function studyView(main, id) {
  const head = el("div", {class: "card", id: "study-head"});
  const casesBox = el("div", {class: "card", id: "cases"});
  const jobsBox = el("div", {class: "card", id: "jobs"});
  const plotsBox = el("div", {class: "card", id: "plots"});
  const measuredBox = el("div", {class: "card", id: "measured"});
  const diagBox = el("div", {class: "card", id: "diagnoses"});
  replace(main, el("div", {class: "crumbs"}, link("#/", "Studies"), " / ", `study ${id}`),
          el("h1", {id: "study-title"}, `Study ${id}`), head, jobsBox, casesBox, plotsBox, measuredBox, diagBox);

  const matrix = await api("GET", `/api/studies/${id}/matrix`);
  const jobCache = new Map();     // job id -> {job, series}: a done job's result never changes
  let lastDone = -1, measured = null;

  const act = async (what, path) => {
    try {
      const out = await api("POST", path, {body: "{}", contentType: "application/json"});
      showMessage(`${what}: ${out.changed !== undefined ? `${out.changed} job(s) changed` : out.state}`);
      await refresh();
    } catch (e) { showMessage(`${what} refused: ${e.message}`, true); }
  };

  const refresh = async () => {
    const study = await api("GET", `/api/studies/${id}`);
    document.getElementById("study-title").textContent = study.name;
    document.title = `${study.name} – Granary`;
    replace(head,
      el("div", {class: "row"}, badge(study.state), progressBar(study.progress, true),
         el("span", {id: "study-progress"}, `${Math.round(study.progress * 100)} %`),
         el("span", {class: "muted"}, `ETA ${fmtDuration(study.eta_s)}`), el("span", {class: "spacer"}),
         el("button", {type: "button", class: "danger", id: "cancel-study",
                       onclick: () => act("Cancel study", `/api/studies/${id}/cancel`)}, "Cancel unfinished jobs"),
         el("button", {type: "button", id: "retry-study",
                       onclick: () => act("Retry study", `/api/studies/${id}/retry`)}, "Retry failed / cancelled")),
      el("div", {class: "facts"},
         ...Object.entries(study.counts).map(([k, v]) => fact(k, el("strong", {}, v))),
         fact("file", study.source_name || "–"), fact("submitted", when(study.submitted_at))));

    // Finished jobs' results, each fetched once.
    await Promise.all(study.jobs.filter((j) => j.state === "done" && !jobCache.has(j.id)).map(async (j) => {
      const [job, series] = await Promise.all([api("GET", `/api/jobs/${j.id}`), api("GET", `/api/jobs/${j.id}/series`)]);
      jobCache.set(j.id, {job, series});
    }));
    renderJobs(study);
    if (study.counts.done !== lastDone) {   // results and plots change only when a job finishes
      lastDone = study.counts.done;
      const results = await api("GET", `/api/studies/${id}/results`);
      renderCases(results);
      await renderPlots(results);
    }
    return !finished(study.state);
  };

  function renderJobs(study) {
    const rows = study.jobs.map((j) => {
      const r = jobCache.get(j.id)?.job.result;
      const seg = jobCache.get(j.id)?.series.segregation || [];
      const fraction = j.state === "done" ? 1 : j.fraction_done;
      return el("tr", {"data-job": j.id, "data-state": j.state},
        el("td", {}, link(`#/job/${j.id}`, `#${j.id}`)), el("td", {}, j.case), el("td", {class: "num"}, j.replicate),
        el("td", {}, badge(j.state)), el("td", {}, j.phase || "–"),
        el("td", {}, progressBar(fraction), " ", fraction !== null ? `${Math.round(fraction * 100)} %` : ""),
        el("td", {class: "num"}, j.attempts),
        el("td", {class: "num"}, r ? (r.flow_valid ? fmt(r.flow_rate_kg_s, 4) : "–") : ""),
        el("td", {class: "num"}, r ? fmt(r.beverloo_kg_s, 4) : ""),
        el("td", {class: "num"}, r ? fmt(r.porosity, 3) : ""),
        el("td", {}, r ? (r.jammed ? el("span", {class: "badge jammed"}, `jammed, ${fmt(r.mass_left_kg, 3)} kg left`) : "flowed") : ""),
        el("td", {}, seg.length ? sparkline(seg.map((s) => [s.cumulative_mass_ratio, s.fines_ratio]),
                                            `phi_F/phi_F0 of ${j.case} r${j.replicate}`) : ""),
        el("td", {class: "error"}, j.error || ""),
        el("td", {}, !finished(j.state) ?
           el("button", {type: "button", class: "small danger", "data-action": "cancel",
                         onclick: () => act(`Cancel job ${j.id}`, `/api/jobs/${j.id}/cancel`)}, "cancel") :
           j.state !== "done" ?
           el("button", {type: "button", class: "small", "data-action": "retry",
                         onclick: () => act(`Retry job ${j.id}`, `/api/jobs/${j.id}/retry`)}, "retry") : ""));
    });
    replace(jobsBox, el("h2", {}, "Jobs: each case and replicate"),
      el("div", {class: "table-scroll"}, el("table", {},
        el("thead", {}, el("tr", {}, ["Job", "Case", "Rep.", "State", "Phase", "Progress", "Attempts",
          "Flow rate (kg/s)", "Beverloo (kg/s)", "Porosity", "Jam", "φF/φF0 vs M/M0", "Error", ""].map(
          (h, i) => el("th", {class: i >= 6 && i <= 9 ? "num" : null}, h)))),
        el("tbody", {}, rows))));
  }

  function renderCases(results) {
    const byName = new Map(matrix.cases.map((c) => [c.case, c.values]));
    const axisName = (a) => a.replace(/^\/particles\//, "").replace(/^\//, "");
    replace(casesBox, el("h2", {}, "Matrix and results per case"),
      el("div", {class: "table-scroll"}, el("table", {id: "matrix"},
        el("thead", {}, el("tr", {}, el("th", {}, "Case"), matrix.axes.map((a) => el("th", {class: "axis num"}, axisName(a))),
          ["Done", "Flow rate (kg/s)", "Beverloo (kg/s)", "Porosity", "Jammed", "4/(4+DR)", "Mean φF/φF0"].map(
            (h, i) => el("th", {class: i < 6 ? "num" : null}, h)))),
        el("tbody", {}, results.cases.map((c) => el("tr", {"data-case": c.case},
          el("td", {}, c.case), (byName.get(c.case) || []).map((v) => el("td", {class: "num"}, fmt(v, 4))),
          el("td", {class: "num"}, `${c.replicates_done} / ${c.replicates}`),
          el("td", {class: "num"}, fmtStat(c.flow_rate_kg_s, 4)), el("td", {class: "num"}, fmtStat(c.beverloo_kg_s, 4)),
          el("td", {class: "num"}, fmtStat(c.porosity, 3)),
          el("td", {class: "num"}, c.replicates_done ? `${c.jammed_replicates} of ${c.replicates_done}` : "–"),
          el("td", {class: "num"}, fmt(c.arteaga_tuzun_limit, 3)),
          el("td", {}, sparkline(c.segregation.map((p) => [p.cumulative_mass_ratio, p.fines_ratio]),
                                 `mean phi_F/phi_F0 of ${c.case}`))))))));
  }

  async function renderPlots(results) {
    const figs = await Promise.all([
      serverPlot(`/api/studies/${id}/plots/discharge.svg`, "Discharged mass vs time"),
      serverPlot(`/api/studies/${id}/plots/segregation.svg`, "φF/φF0 vs M/M0"),
      serverPlot(`/api/studies/${id}/plots/flowrate.svg`, "Flow rate vs fines fraction (with Beverloo)")]);
    figs.push(el("figure", {id: "measured-vs-simulated"},
                 el("figcaption", {}, "Simulated mean φF/φF0 (lines) beside the measured data (points)"),
                 comparisonChart(results)));
    replace(plotsBox, el("h2", {}, "Plots"), el("div", {class: "plots"}, figs));
  }

  // The simulated mean curves with the current measured fines ratios of the same cases.
  function comparisonChart(results) {
    const series = [];
    results.cases.forEach((c, k) => {
      const colour = COLOURS[k % COLOURS.length];
      series.push({label: c.case, colour, x: c.segregation.map((p) => p.cumulative_mass_ratio),
                   y: c.segregation.map((p) => p.fines_ratio)});
      const mix = measured?.mixtures.find((m) => m.case === c.case);
      if (!mix) return;
      const rows = measured.data.rows.filter((r) => r.mixture === mix.mixture && r.quantity === "fines_ratio");
      if (rows.length) series.push({label: `${mix.mixture} measured`, colour, markers: true,
                                    x: rows.map((r) => r.x), y: rows.map((r) => r.y)});
    });
    return chart({title: "Segregation: simulated and measured", xLabel: "M/M0", yLabel: "φF/φF0", series,
                  xMin: 0, xMax: 1});
  }

  // ---- measured data: upload (the error next to the line it names) and the current version.
  const current = el("div", {id: "measured-current"});
  const text = el("textarea", {id: "measured-text", spellcheck: "false",
                               placeholder: "mixture,dr,fines_fraction,quantity,x,y[,y_err]\nA,2.16,0.1,fines_ratio,0.2,1.3"});
  const file = el("input", {type: "file", id: "measured-file", accept: ".csv,.json,text/csv,application/json"});
  const feedback = el("div", {id: "measured-feedback"});
  file.addEventListener("change", async () => { if (file.files[0]) text.value = await file.files[0].text(); });
  const upload = async () => {
    const body = text.value;
    const isJson = body.trimStart().startsWith("{");
    const name = file.files[0]?.name;
    const query = name && /^[\x21-\x7e]{1,255}$/.test(name) ? `?file=${encodeURIComponent(name)}` : "";
    try {
      const out = await api("POST", `/api/studies/${id}/measured${query}`,
                            {body, contentType: isJson ? "application/json" : "text/csv"});
      replace(feedback, el("div", {class: "ok-box"}, `Stored as version ${out.version}: ` +
              out.mixtures.map((m) => `${m.mixture} → ${m.case}`).join(", ")));
      await loadMeasured();
      lastDone = -1; await refresh();
    } catch (e) {
      replace(feedback, uploadError(body, e));
    }
  };
  replace(measuredBox, el("h2", {}, "Measured data"), current,
    el("h3", {}, "Upload a new version (CSV or JSON)"), el("div", {class: "row"}, file),
    text, el("div", {class: "row"}, el("button", {type: "button", class: "primary", id: "measured-upload", onclick: upload},
                                       "Validate and upload")), feedback);
  async function loadMeasured() {
    try {
      measured = await api("GET", `/api/studies/${id}/measured`);
      replace(current, el("p", {}, `Version ${measured.version} of ${measured.versions}`,
                         measured.source_name ? `, ${measured.source_name}` : "", `, uploaded ${when(measured.uploaded_at)}`),
        el("table", {id: "measured-mixtures"}, el("thead", {}, el("tr", {}, ["Mixture", "DR", "Fines fraction", "Case",
          "Quantities (points)"].map((h, i) => el("th", {class: i === 1 || i === 2 ? "num" : null}, h)))),
           el("tbody", {}, measured.mixtures.map((m) => el("tr", {},
             el("td", {}, m.mixture), el("td", {class: "num"}, fmt(m.dr, 4)), el("td", {class: "num"}, fmt(m.fines_fraction, 3)),
             el("td", {}, m.case), el("td", {}, Object.entries(m.quantities).map(([q, n]) => `${q} (${n})`).join(", ")))))));
    } catch (e) {
      measured = null;
      replace(current, el("p", {class: "muted"}, e.status === 404 ? "No measured data uploaded yet." : e.message));
    }
  }

  // ---- diagnoses
  const diagList = el("div", {id: "diagnosis-list"});
  const options = el("textarea", {id: "diagnosis-options", class: "short", spellcheck: "false"});
  options.value = '{"baseline_replicates": 2, "fit_replicates": 1}';
  const diagFeedback = el("div");
  const startDiagnosis = async () => {
    try {
      const out = await api("POST", `/api/studies/${id}/diagnose`, {body: options.value || "{}", contentType: "application/json"});
      location.hash = `#/diagnosis/${out.id}`;
    } catch (e) { replace(diagFeedback, el("div", {class: "error-box"}, e.message)); }
  };
  replace(diagBox, el("h2", {}, "Diagnoses against the measured data"), diagList,
    el("h3", {}, "Start a diagnosis (options: server/API.md)"), options,
    el("div", {class: "row"}, el("button", {type: "button", class: "primary", id: "diagnose", onclick: startDiagnosis},
                                 "Start diagnosis")), diagFeedback);
  async function loadDiagnoses() {
    const list = await api("GET", `/api/studies/${id}/diagnoses`);
    const items = list.diagnoses || list;
    replace(diagList, items.length ? el("table", {}, el("thead", {}, el("tr", {}, ["Diagnosis", "Status", "Stage",
                                                                                   "Progress", "Verdict"].map((h) => el("th", {}, h)))),
      el("tbody", {}, items.map((d) => el("tr", {}, el("td", {}, link(`#/diagnosis/${d.id}`, `#${d.id}`)),
        el("td", {}, badge(d.status)), el("td", {}, d.progress?.stage || "–"),
        el("td", {}, progressBar(d.progress?.fraction)), el("td", {}, d.verdict || "–"))))) :
      el("p", {class: "muted"}, "None yet."));
  }

  await loadMeasured();
  const active = await refresh();
  await loadDiagnoses().catch((e) => replace(diagList, el("p", {class: "muted"}, e.message)));
  view.refresh = async () => { const a = await refresh(); await loadDiagnoses().catch(() => {}); return a; };
  schedule(active);
}

// The upload's text as numbered lines with the refusal right after the line it names
// ("line 7, column y"); a refusal of no particular line ("dataset", "/rows/6/y") above them.
function uploadError(body, e) {
  const m = /^line (\d+)/.exec(e.field || "");
  const box = el("div", {class: "upload-error"});
  if (!m) {
    box.append(el("div", {class: "error-box csv-error"}, e.field ? `${e.field}: ${e.reason}` : e.reason || e.message));
    return box;
  }
  const bad = Number(m[1]);
  const lines = body.split(/\r?\n/);
  if (lines.length && lines[lines.length - 1] === "") lines.pop();
  const first = Math.max(1, bad - 3), last = Math.min(Math.max(lines.length, bad), bad + 3);
  const list = el("ol", {class: "csv-lines", start: first});
  for (let n = first; n <= last; ++n) {
    list.append(el("li", {class: n === bad ? "bad-line" : null, "data-line": n, value: n}, lines[n - 1] ?? ""));
    if (n === bad) list.append(el("li", {class: "csv-error", "data-error-line": n}, `${e.field}: ${e.reason}`));
  }
  box.append(el("div", {class: "error-box"}, `Refused, nothing stored: ${e.field}`), list);
  return box;
}

// ---- one job

// The job's ParaView series (GET /api/jobs/{id}/vtk.tar) when the server keeps one, else why not.
function vtkNote(j, id) {
  if (j.vtk) return el("a", {id: "vtk", href: `/api/jobs/${id}/vtk.tar`, download: ""},
                       `VTK series for ParaView (.tar, ${(j.vtk.size_bytes / 1e6).toFixed(j.vtk.size_bytes < 1e5 ? 3 : 1)} MB)`);
  if (j.vtk_refused) return el("span", {class: "muted", id: "vtk"},
                               `no VTK series kept: ${j.vtk_refused.reason}`);
  if (!(j.case_input?.run?.vtk_interval_s > 0)) return el("span", {class: "muted", id: "vtk"},
                                                          "no VTK series: set run.vtk_interval_s");
  return el("span", {class: "muted", id: "vtk"}, j.state === "done" ? "no VTK series was kept for this job"
                                                                    : "VTK series once the job is done");
}

async function jobView(main, id) {
  const head = el("div", {class: "card"}), attempts = el("div", {class: "card"}), plots = el("div", {class: "card", id: "job-plots"});
  replace(main, el("div", {class: "crumbs", id: "job-crumbs"}, link("#/", "Studies"), " / ", `job ${id}`),
          el("h1", {id: "job-title"}, `Job ${id}`), head, plots, attempts);
  let plotted = false;
  const refresh = async () => {
    const j = await api("GET", `/api/jobs/${id}`);
    replace(document.getElementById("job-crumbs"), link("#/", "Studies"), " / ",
            link(`#/study/${j.study_id}`, `study ${j.study_id}`), " / ", `job ${id}`);
    document.getElementById("job-title").textContent = `${j.case}, replicate ${j.replicate}`;
    const p = j.progress, r = j.result;
    replace(head,
      el("div", {class: "row"}, badge(j.state), progressBar(j.state === "done" ? 1 : p?.fraction_done, true),
         el("span", {}, p ? `${p.phase}, ${Math.round(p.fraction_done * 100)} %, t = ${fmt(p.simulated_time_s, 3)} s, ` +
                            `${p.particles_inside} particles inside, ETA ${fmtDuration(p.eta_s)}` : ""),
         el("span", {class: "spacer"}),
         !finished(j.state) ? el("button", {type: "button", class: "danger", "data-action": "cancel", onclick: async () => {
           try { await api("POST", `/api/jobs/${id}/cancel`, {body: "{}", contentType: "application/json"}); await refresh(); }
           catch (e) { showMessage(`Cancel refused: ${e.message}`, true); } }}, "Cancel job") :
         j.state !== "done" ? el("button", {type: "button", "data-action": "retry", onclick: async () => {
           try { await api("POST", `/api/jobs/${id}/retry`, {body: "{}", contentType: "application/json"}); await refresh(); }
           catch (e) { showMessage(`Retry refused: ${e.message}`, true); } }}, "Retry job") : null),
      j.error ? el("div", {class: "error-box"}, j.error) : null,
      el("div", {class: "facts"}, fact("DR", fmt(j.diameter_ratio, 4)), fact("fines fraction", fmt(j.fines_fraction, 3)),
         fact("attempts", `${j.attempts.length} (${j.failures} failed of at most ${j.max_failures})`),
         fact("seed", j.provenance.seed), fact("engine", j.provenance.engine_version || "–"),
         fact("flow rate", r ? (r.flow_valid ? `${fmt(r.flow_rate_kg_s, 4)} kg/s (R² ${fmt(r.flow_r_squared, 4)})` : "no fit") : "–"),
         fact("Beverloo", r ? `${fmt(r.beverloo_kg_s, 4)} kg/s` : "–"), fact("porosity", r ? fmt(r.porosity, 3) : "–"),
         fact("jam", r ? (r.jammed ? `jammed, ${fmt(r.mass_left_kg, 3)} kg left` : "flowed out") : "–"),
         fact("particles", r ? r.particle_count : "–"), fact("wall time", r ? fmtDuration(r.wall_seconds) : "–")),
      el("div", {class: "row"}, j.state === "done" ? link(`/api/jobs/${id}/timeseries.csv`, "time series (CSV)") : null,
         link(`/api/jobs/${id}`, "job JSON"),
         vtkNote(j, id)));
    replace(attempts, el("h2", {}, "Attempts"), el("table", {}, el("thead", {}, el("tr", {},
      ["#", "State", "Worker", "Host", "Resumed", "Started", "Ended", "Error"].map((h) => el("th", {}, h)))),
      el("tbody", {}, j.attempts.map((a) => el("tr", {}, el("td", {}, a.number), el("td", {}, badge(a.state)),
        el("td", {}, a.worker_id), el("td", {}, a.host), el("td", {}, a.resumed_from_checkpoint ? "yes" : "no"),
        el("td", {}, when(a.started_at)), el("td", {}, when(a.ended_at)), el("td", {class: "error"}, a.error || ""))))));
    if (j.state === "done" && !plotted) {
      plotted = true;
      const s = await api("GET", `/api/jobs/${id}/series`);
      const massSeries = [{label: "discharged", x: s.time_s, y: s.discharged_kg}, {label: "inside", x: s.time_s, y: s.inside_kg}];
      s.species.forEach((name, k) => massSeries.push({label: `discharged ${name}`, x: s.time_s, dashed: true,
                                                    y: s.discharged_kg_by_species[k]}));
      replace(plots, el("h2", {}, "Time series"), el("div", {class: "plots"},
        el("figure", {id: "timeseries-plot"}, el("figcaption", {}, s.flow.valid ?
           `Mass vs time since the stopper opened; shaded: the flow-rate fit window (${fmt(s.flow.rate_kg_s, 4)} kg/s)` :
           "Mass vs time since the stopper opened"),
           chart({title: "Discharged and inside mass", xLabel: "t (s)", yLabel: "mass (kg)", series: massSeries, yMin: 0,
                  band: s.flow.valid ? [s.flow.window_start_s, s.flow.window_end_s] : null})),
        el("figure", {id: "job-segregation"}, el("figcaption", {}, "Trolley samples of the discharged stream"),
           chart({title: "Segregation curve", xLabel: "M/M0", yLabel: "φF/φF0", xMin: 0, xMax: 1,
                  series: [{label: "φF/φF0", x: s.segregation.map((p) => p.cumulative_mass_ratio),
                            y: s.segregation.map((p) => p.fines_ratio), markers: true}]}))));
    } else if (j.state !== "done") {
      replace(plots, el("h2", {}, "Time series"), el("p", {class: "muted"}, "The time series is shown once the job is done."));
    }
    return !finished(j.state);
  };
  view.refresh = refresh;
  schedule(await refresh());
}

// ---- one diagnosis

async function diagnosisView(main, id) {
  const head = el("div", {class: "card", id: "diagnosis-head"}), report = el("div", {id: "diagnosis-report"});
  replace(main, el("div", {class: "crumbs", id: "diag-crumbs"}, link("#/", "Studies"), " / ", `diagnosis ${id}`),
          el("h1", {}, `Diagnosis ${id}`), head, report);
  let shown = false;
  const refresh = async () => {
    const d = await api("GET", `/api/diagnoses/${id}`);
    replace(document.getElementById("diag-crumbs"), link("#/", "Studies"), " / ",
            link(`#/study/${d.study_id}`, `study ${d.study_id}`), " / ", `diagnosis ${id}`);
    const p = d.progress || {};
    replace(head, el("div", {class: "row"}, badge(d.status), progressBar(d.status === "done" ? 1 : p.fraction, true),
        el("span", {}, `stage ${p.stage || "–"}: ${p.runs_done ?? 0} of ${p.runs_planned ?? 0} runs`), el("span", {class: "spacer"}),
        !finished(d.status) ? el("button", {type: "button", class: "danger", onclick: async () => {
          try { await api("POST", `/api/diagnoses/${id}/cancel`, {body: "{}", contentType: "application/json"}); await refresh(); }
          catch (e) { showMessage(`Cancel refused: ${e.message}`, true); } }}, "Cancel diagnosis") : null),
      el("p", {class: "muted"}, p.message || ""),
      d.jobs ? el("div", {class: "facts"}, Object.entries(d.jobs).map(([k, v]) => fact(`runs ${k}`, el("strong", {}, v)))) : null,
      d.error ? el("div", {class: "error-box"}, d.error) : null);
    if (d.status === "done" && d.report && !shown) {
      shown = true;
      const text = await api("GET", `/api/diagnoses/${id}/report.txt`, {text: true}).catch((e) => e.message);
      replace(report, diagnosisReport(d.report), el("div", {class: "card"}, el("h2", {}, "Report (text)"),
                                                    el("pre", {class: "report"}, text)));
    }
    return !finished(d.status);
  };
  view.refresh = refresh;
  schedule(await refresh());
}

// Measured vs simulated and the residuals per case, before (the baseline) and after the first
// named cause (its fitted comparison), as the report's JSON has them.
function diagnosisReport(r) {
  const cause = r.candidates.find((c) => r.causes.length && c.name === r.causes[0]);
  const after = cause?.fitted_comparison;
  const card = el("div", {class: "card"}, el("h2", {}, `Verdict: ${r.verdict.replaceAll("_", " ")}`),
                  el("p", {}, r.summary),
                  el("p", {class: "muted"}, `Training: ${r.training_cases.join(", ")}; held out: ${r.held_out_cases.join(", ")}`));
  const figs = [];
  for (const c of r.baseline.cases) {
    const a = after?.cases.find((x) => x.case === c.case);
    const fr = c.fines_ratio;
    if (!fr) continue;
    const series = [{label: "measured", x: fr.x, y: fr.measured, markers: true, colour: "#1d2433"},
                    {label: "baseline", x: fr.x, y: fr.simulated_mean, colour: COLOURS[0]}];
    if (a?.fines_ratio) series.push({label: cause.name, x: a.fines_ratio.x, y: a.fines_ratio.simulated_mean, colour: COLOURS[1]});
    figs.push(el("figure", {}, el("figcaption", {}, `${c.case} (${c.mixture})`),
                 chart({title: `${c.case}: φF/φF0`, xLabel: "M/M0", yLabel: "φF/φF0", series})));
    const res = [{label: "baseline", x: fr.x, y: fr.residual, markers: true, colour: COLOURS[0]}];
    if (a?.fines_ratio) res.push({label: cause.name, x: a.fines_ratio.x, y: a.fines_ratio.residual, markers: true, colour: COLOURS[1]});
    figs.push(el("figure", {}, el("figcaption", {}, `${c.case}: simulated − measured`),
                 chart({title: `${c.case}: residual`, xLabel: "M/M0", yLabel: "residual", series: res, zeroLine: true})));
  }
  card.append(el("div", {class: "plots"}, figs));
  card.append(el("h3", {}, "Candidates"), el("table", {}, el("thead", {}, el("tr", {},
    ["Rank", "Candidate", "Fitted", "Improvement z", "Explained", "Significant", "Note"].map((h) => el("th", {}, h)))),
    el("tbody", {}, r.candidates.map((c) => el("tr", {}, el("td", {class: "num"}, c.rank), el("td", {}, c.name),
      el("td", {}, c.fitted ? Object.entries(c.fitted).map(([k, v]) => `${k} = ${fmt(v, 3)}`).join(", ") : "–"),
      el("td", {class: "num"}, fmt(c.improvement_z, 3)), el("td", {class: "num"}, fmt(c.explained_fraction, 2)),
      el("td", {}, c.significant ? "yes" : "no"), el("td", {class: "muted"}, c.note || ""))))));
  return card;
}

// ------------------------------------------------------------------------------------- start

document.addEventListener("DOMContentLoaded", () => {
  document.getElementById("forget-token").addEventListener("click", () => {
    sessionStorage.removeItem(TOKEN_KEY); updateTokenState();
  });
  updateTokenState();
  window.addEventListener("hashchange", route);
  route();
});
