/* pibrick configurator (plain JS, no build step, nothing from the internet).
 *
 * The page edits one configuration at a time (the JSON document of GET /api/v1/configurations/{id}).
 * - Every change is checked locally (finite numbers, required fields), then the unsaved document is
 *   POSTed to /api/v1/configurations/analysis (debounced); a 422 answer's detail[].loc is mapped to
 *   the input it names (["body","modules",2,"station_m"] -> #f-modules-2-station_m).
 * - Save is a PUT with If-Match: <revision the form is based on>; 412 shows the conflict.
 * - While a configuration is open the page polls GET .../{id}/revision every pollIntervalMs and
 *   reloads the form when the stored revision changed and the form has no unsaved edits.
 * - Download links come from /openapi.json: every GET /api/v1/configurations/{config_id}/<name>
 *   tagged "artefacts".
 */
(function () {
  "use strict";

  const { el, api, detailText, num: fmtNum, devClass, plain } = window.pibrickDom;

  const CFG = JSON.parse(document.body.dataset.config || "{}");
  const POLL_MS = CFG.pollIntervalMs || 500;
  const SERVER_FIELDS = ["id", "revision", "content_hash", "created_at", "updated_at"];
  const AXLE_KINDS = ["steer_axle", "drive_axle", "tandem_drive", "tag_axle", "pusher_axle"];

  const S = {
    id: null,
    revision: null, // stored revision the form is based on
    storedRevision: null, // newest revision seen on the server
    doc: null,
    baseline: null, // JSON of the document as loaded/saved
    dirty: false,
    saving: false,
    clientErrors: {}, // field id -> message
    analysisSeq: 0,
    analysisCount: 0,
    analysisCtrl: null,
    analysisTimer: null,
    pollInFlight: false,
    pollTimes: [],
    artefacts: [],
    openSeq: 0,
  };
  window.pibrick = { state: S };
  window.pibrick.openConfig = (id, opts) => openConfig(id, opts); // hook: runs.js opens the revision its upload saved

  const $ = (id) => document.getElementById(id);

  function now() {
    return new Date().toLocaleTimeString();
  }

  // ---------------------------------------------------------------- document access
  function pathParts(path) {
    return path.split(".").map((p) => (/^\d+$/.test(p) ? Number(p) : p));
  }
  function getPath(obj, path) {
    let o = obj;
    for (const p of pathParts(path)) {
      if (o === null || o === undefined) return undefined;
      o = o[p];
    }
    return o;
  }
  function setPath(obj, path, value) {
    const parts = pathParts(path);
    let o = obj;
    for (const p of parts.slice(0, -1)) o = o[p];
    o[parts[parts.length - 1]] = value;
  }
  function fieldId(path) {
    return "f-" + path.replace(/\./g, "-");
  }
  function stripServer(data) {
    const doc = JSON.parse(JSON.stringify(data));
    for (const k of SERVER_FIELDS) delete doc[k];
    return doc;
  }

  // ---------------------------------------------------------------- state display
  function updateState() {
    const open = $("open-state");
    const has = S.doc !== null;
    for (const id of ["save", "save-as-new", "discard", "add-module", "add-kind"]) $(id).disabled = !has;
    $("discard").disabled = !has || !S.dirty;
    if (!has) return;
    const label = S.id ? `${S.doc.name} \u00b7 revision ${S.revision}` : S.doc.name;
    open.textContent = S.dirty ? `${label} \u00b7 unsaved edits` : `${label} \u00b7 saved`;
    open.classList.toggle("dirty", S.dirty);
    document.body.dataset.revision = S.revision === null ? "" : String(S.revision);
    document.body.dataset.dirty = S.dirty ? "1" : "0";
  }

  function banner(text, buttons) {
    const b = $("banner");
    b.replaceChildren();
    if (!text) {
      b.hidden = true;
      return;
    }
    b.append(el("span", { text }));
    if (buttons && buttons.length) {
      const row = el("div", { class: "actions" });
      for (const [label, fn] of buttons) row.append(el("button", { type: "button", onclick: fn, text: label }));
      b.append(row);
    }
    b.hidden = false;
  }

  function markDirty() {
    const was = S.dirty;
    S.dirty = JSON.stringify(S.doc) !== S.baseline;
    updateState();
    if (was !== S.dirty) renderDownloads();
  }

  // ---------------------------------------------------------------- form
  function inputFor(f, path, value) {
    const id = fieldId(path);
    const common = { id, name: path, "data-path": path, "data-kind": f.kind, "aria-describedby": "e-" + id, title: f.help || null };
    let input;
    if (f.kind === "select") {
      input = el("select", common, ...CFG.moduleKinds.map((k) => el("option", { value: k, text: k.replace(/_/g, " ") })));
      input.value = value;
    } else {
      input = el("input", Object.assign(common, {
        type: "text",
        inputmode: f.kind === "number" ? "decimal" : null,
        "data-optional": f.optional ? "1" : null,
        placeholder: f.optional ? shortPlaceholder(f.help) : null,
        autocomplete: "off",
      }));
      input.value = displayValue(value, path);
    }
    return el("div", { class: "field" }, el("label", { for: id, text: f.label }), input,
      el("span", { class: "field-error", id: "e-" + id, "aria-live": "polite" }));
  }

  /** A stored number as the form shows it, rounded to what it means: lengths and stations [m] to
   * the mm, other quantities to 4 significant digits (3.33333333333 -> 3.333, 4.3999999999999995
   * -> 4.4). Only the display: the document keeps the exact value until the field is edited. */
  function displayValue(v, path) {
    if (v === null || v === undefined) return "";
    if (typeof v !== "number") return String(v);
    if (path && /_m$/.test(path)) return String(Number(v.toFixed(3)));
    return String(Number(v.toPrecision(4)));
  }

  /** A placeholder that fits the field: "blank: estimated" -> "estimated"; the full help is the title. */
  function shortPlaceholder(help) {
    if (!help) return null;
    return /default/.test(help) ? "default" : /estimated/.test(help) ? "estimated" : help.split(/[:;,(]/)[0];
  }

  function moduleLegend(i, m) {
    return `Module ${i + 1}: ${m.id} (${String(m.kind).replace(/_/g, " ")})`;
  }

  function renderModules() {
    const box = $("modules");
    box.replaceChildren();
    const mods = S.doc.modules;
    mods.forEach((m, i) => {
      const legendText = el("span", { class: "module-title", id: `m-title-${i}`, text: moduleLegend(i, m) });
      const tools = el("span", { class: "tools" },
        el("button", { type: "button", class: "small", "data-action": "up", "data-index": i, disabled: i === 0,
          "aria-label": `Move module ${i + 1} (${m.id}) up`, text: "\u2191 Up" }),
        el("button", { type: "button", class: "small", "data-action": "down", "data-index": i, disabled: i === mods.length - 1,
          "aria-label": `Move module ${i + 1} (${m.id}) down`, text: "\u2193 Down" }),
        el("button", { type: "button", class: "small", "data-action": "remove", "data-index": i, disabled: mods.length <= 1,
          "aria-label": `Remove module ${i + 1} (${m.id})`, text: "Remove" }));
      const grid = el("div", { class: "grid" });
      for (const f of CFG.moduleFields) grid.append(inputFor(f, `modules.${i}.${f.path}`, m[f.path]));
      box.append(el("fieldset", { class: "module", id: `module-${i}` }, el("legend", {}, legendText, tools), grid));
    });
  }

  function renderForm() {
    const focusId = document.activeElement && document.activeElement.id;
    for (const input of document.querySelectorAll("#config-form [data-path]:not([id^='f-modules-'])")) {
      input.value = displayValue(getPath(S.doc, input.dataset.path), input.dataset.path);
      input.disabled = false;
    }
    tyreLawFields();
    renderModules();
    if (focusId && $(focusId)) $(focusId).focus();
    S.clientErrors = {};
    clearErrors();
    updateState();
  }

  /** The cornering coefficient applies to the linear tyre law only: greyed out for the others. */
  function tyreLawFields() {
    const coeff = $("f-truck-cornering_coefficient_per_rad");
    if (!coeff || !S.doc) return;
    const linear = S.doc.truck.tyre === "linear";
    coeff.disabled = !linear;
    coeff.title = linear ? "axle stiffness per unit axle load (the linear tyre law)"
      : "used by the linear tyre law only; the chosen tyre law estimates the stiffnesses from the axle loads";
  }

  function parseInput(input) {
    const raw = input.value.trim();
    const kind = input.dataset.kind;
    const path = input.dataset.path;
    const lab = document.querySelector(`label[for="${input.id}"]`);
    const name = lab ? lab.textContent.trim() : plain(path.split(".").pop());
    if (kind === "text" || kind === "select") {
      if (!raw) return { error: `${name} must not be empty` };
      return { value: kind === "select" ? input.value : raw };
    }
    if (raw === "") {
      if (input.dataset.optional) return { value: null };
      return { error: `${name} is required (a number)` };
    }
    return parseNumber(raw, name);
  }

  /** A typed number: a decimal point or a decimal comma ("3,5" = 3.5); thousands separators
   * (spaces, apostrophes, a comma and a point together, several commas) are refused. */
  function parseNumber(raw, name) {
    if (/\d[\s'\u00a0\u202f]+\d/.test(raw) || (raw.includes(",") && raw.includes(".")) || (raw.match(/,/g) || []).length > 1) {
      return { error: `${name}: write the number without thousands separators, e.g. 12000 or 3.5 (a comma is read as the decimal point)` };
    }
    const x = Number(raw.replace(",", "."));
    if (!Number.isFinite(x)) return { error: `${name} must be a finite number, got "${raw}"` };
    return { value: x };
  }

  function onFieldInput(e) {
    const input = e.target;
    if (!input.dataset || !input.dataset.path || !S.doc) return;
    const res = parseInput(input);
    if (res.error) {
      S.clientErrors[input.id] = res.error;
    } else {
      delete S.clientErrors[input.id];
      setPath(S.doc, input.dataset.path, res.value);
      if (input.dataset.path === "truck.tyre") tyreLawFields();
      const m = /^modules\.(\d+)\.(id|kind)$/.exec(input.dataset.path);
      if (m) {
        const i = Number(m[1]);
        $(`m-title-${i}`).textContent = moduleLegend(i, S.doc.modules[i]);
      }
    }
    setFieldError(input.id, S.clientErrors[input.id] || "");
    markDirty();
    scheduleAnalysis();
  }

  function uniqueModuleId(kind) {
    const base = kind.replace(/_axle$/, "").replace(/_/g, "-");
    const ids = new Set(S.doc.modules.map((m) => m.id));
    for (let n = 1; ; n++) {
      const id = n === 1 && !ids.has(base) ? base : `${base}-${n}`;
      if (!ids.has(id)) return id;
    }
  }

  function addModule() {
    const kind = $("add-kind").value;
    const axles = S.doc.modules.filter((m) => AXLE_KINDS.includes(m.kind)).map((m) => m.station_m);
    let station = S.doc.truck.cog_station_m;
    if (AXLE_KINDS.includes(kind)) station = axles.length ? Math.max(...axles) + 1.4 : 0;
    S.doc.modules.push({
      id: uniqueModuleId(kind), kind, station_m: Number(station.toFixed(3)),
      steer_ratio: kind === "steer_axle" ? 1 : 0, cornering_stiffness_n_per_rad: null,
      tandem_spread_m: 1.32, ballast_g: kind === "ballast" ? 100 : 0,
    });
    afterModulesChanged();
    const i = S.doc.modules.length - 1;
    $(fieldId(`modules.${i}.station_m`)).focus();
  }

  function moduleAction(action, i) {
    const mods = S.doc.modules;
    let focus = null;
    if (action === "up" && i > 0) {
      [mods[i - 1], mods[i]] = [mods[i], mods[i - 1]];
      focus = `[data-action="up"][data-index="${i - 1}"]`;
    } else if (action === "down" && i < mods.length - 1) {
      [mods[i + 1], mods[i]] = [mods[i], mods[i + 1]];
      focus = `[data-action="down"][data-index="${i + 1}"]`;
    } else if (action === "remove" && mods.length > 1) {
      mods.splice(i, 1);
      focus = `[data-action="remove"][data-index="${Math.min(i, mods.length - 1)}"]`;
    } else return;
    afterModulesChanged();
    const f = focus && document.querySelector(focus);
    if (f && !f.disabled) f.focus();
    else $("add-module").focus();
  }

  function afterModulesChanged() {
    // module indices moved: local errors of module fields no longer point at the right inputs
    for (const id of Object.keys(S.clientErrors)) if (id.startsWith("f-modules-")) delete S.clientErrors[id];
    renderModules();
    clearErrors();
    markDirty();
    scheduleAnalysis(0);
  }

  // ---------------------------------------------------------------- field messages
  function setFieldError(id, msg) {
    const span = $("e-" + id);
    if (span) span.textContent = msg;
    const input = $(id);
    if (input) {
      input.classList.toggle("invalid", !!msg);
      if (msg) input.setAttribute("aria-invalid", "true");
      else input.removeAttribute("aria-invalid");
    }
  }

  function clearErrors() {
    for (const span of document.querySelectorAll(".field-error")) {
      const id = span.id.slice(2);
      if (!S.clientErrors[id]) setFieldError(id, "");
    }
    $("form-error").textContent = "";
    for (const [id, msg] of Object.entries(S.clientErrors)) setFieldError(id, msg);
  }

  /** Show a 422 detail next to the fields its loc names; the rest above the form. */
  function showErrors(detail) {
    clearErrors();
    const general = [];
    const items = Array.isArray(detail) ? detail : [{ loc: [], msg: detailText(detail) }];
    for (const item of items) {
      let loc = (item.loc || []).slice();
      if (["body", "configuration", "query", "path"].includes(loc[0])) loc = loc.slice(1);
      let placed = false;
      for (let n = loc.length; n > 0 && !placed; n--) {
        const id = "f-" + loc.slice(0, n).join("-");
        if ($("e-" + id)) {
          const prev = $("e-" + id).textContent;
          setFieldError(id, prev ? `${prev}; ${plain(item.msg)}` : plain(item.msg));
          placed = true;
        }
      }
      if (!placed) general.push(detailText([item]));
    }
    $("form-error").textContent = general.join("\n");
  }

  // ---------------------------------------------------------------- analysis
  function scheduleAnalysis(delay) {
    clearTimeout(S.analysisTimer);
    // 100 ms after the last keystroke: an older request still out is aborted by the newer one
    S.analysisTimer = setTimeout(runAnalysis, delay === undefined ? 100 : delay);
  }

  async function runAnalysis() {
    if (!S.doc) return;
    const results = $("results");
    if (Object.keys(S.clientErrors).length) {
      results.classList.add("stale");
      $("results-state").textContent = "(not updated: fix the marked fields)";
      return;
    }
    const seq = ++S.analysisSeq;
    if (S.analysisCtrl) S.analysisCtrl.abort();
    const ctrl = new AbortController();
    S.analysisCtrl = ctrl;
    results.setAttribute("aria-busy", "true");
    const t0 = performance.now();
    let r;
    try {
      r = await api("POST", "/api/v1/configurations/analysis", S.doc, { signal: ctrl.signal });
    } catch (err) {
      if (err.name === "AbortError") return;
      $("form-error").textContent = `analysis request failed: ${err.message}`;
      return;
    } finally {
      if (seq === S.analysisSeq) results.setAttribute("aria-busy", "false");
    }
    if (seq !== S.analysisSeq) return;
    const ms = Math.round(performance.now() - t0);
    if (r.status === 200) {
      clearErrors();
      renderResults(r.data);
      document.dispatchEvent(new CustomEvent("pibrick:analysis", { detail: r.data })); // trailer.js and other panels
      results.classList.remove("stale");
      $("results-state").textContent = `(updated ${now()}, ${ms} ms)`;
      // when the numbers shown were drawn and of which stored revision (bench/bench_page.py)
      document.body.dataset.resultsAt = String(performance.timeOrigin + performance.now());
      document.body.dataset.resultsRevision = S.dirty ? "" : String(S.revision);
      S.analysisCount++;
      document.body.dataset.analysisCount = String(S.analysisCount);
    } else if (r.status === 422) {
      showErrors(r.data.detail);
      results.classList.add("stale");
      $("results-state").textContent = "(not updated: the configuration is not valid)";
      document.body.dataset.analysisRejected = String(seq);
    } else {
      $("form-error").textContent = `analysis failed (${r.status}): ${detailText(r.data && r.data.detail)}`;
      results.classList.add("stale");
    }
  }

  const fullSpeed = window.pibrickDom.speedFull;

  function figure(value, what, id) {
    return el("div", { class: "figure" }, el("span", { class: "value", id, text: value }), el("span", { class: "what", text: what }));
  }

  function renderResults(a) {
    const body = $("results-body");
    body.replaceChildren();
    const v = a.verdict;
    body.append(el("p", { class: `verdict ${v.similar ? "similar" : "not-similar"}`, id: "r-verdict", text: `Verdict: ${v.text}.` }));
    const checks = el("table", { class: "data", id: "r-checks" },
      el("thead", {}, el("tr", {}, ...["check", "value", "status", "how"].map((h) => el("th", { scope: "col", text: h })))));
    const cb = el("tbody");
    for (const c of v.checks.filter((c) => c.kind !== "pi_group")) {
      cb.append(el("tr", { class: c.within ? "" : "bad" },
        el("td", { text: c.check }), el("td", { text: `${fmtNum(c.value_percent, 3)} %` }),
        el("td", { text: c.within ? "within" : "exceeds" }), el("td", { text: plain(c.detail) })));
    }
    checks.append(cb);
    const us = a.scale_model_speed_mps;
    const rPred = a.predicted_full_size_turning_radius_m;
    const rFull = a.full_size.steady_state.turning_radius_m;
    const k = a.length_scale;
    const scale = figure(`1:${Math.round(k)}`, `length scale (${plain(a.length_scale_source)})`, "r-scale");
    scale.title = scale.firstChild.title = `exact length scale factor k_l = ${fmtNum(k, 6)} (full size / LEGO)`;
    body.append(el("div", { class: "headline" },
      figure(fullSpeed(a.full_size.speed_mps), "full-size test speed", "r-speed-full"),
      figure(`${fmtNum(us, 3)} m/s`, "scale-model speed", "r-speed"),
      scale,
      figure(rPred === null ? "straight" : `${fmtNum(rPred, 4)} m`, "predicted full-size radius k_l R_s", "r-radius"),
      figure(rFull === null ? "straight" : `${fmtNum(rFull, 4)} m`, "full-size radius (model)", "r-radius-full"),
      figure(`${fmtNum(100 * a.similarity_error.magnitude, 3)} %`, "similarity error |yaw-rate response|", "r-simerr")));
    body.append(el("h3", { text: `Checks of the verdict besides the Pi groups (tolerance ${fmtNum(v.tolerance_percent, 3)} %)` }), checks);

    const pi = el("table", { class: "data", id: "r-pi" },
      el("thead", {}, el("tr", {}, ...["Pi group", "expression", "full size", "scale model", "deviation"].map((h) => el("th", { scope: "col", text: h })))));
    const tb = el("tbody");
    for (const g of a.pi_groups) {
      const dev = g.deviation;
      tb.append(el("tr", {},
        el("td", { text: g.name }), el("td", {}, el("code", { text: g.expression })),
        el("td", { text: fmtNum(g.full_size, 4) }), el("td", { text: fmtNum(g.scale_model, 4) }),
        el("td", { class: devClass(dev), "data-deviation": dev, text: dev === null ? "\u2013" : `${dev >= 0 ? "+" : ""}${fmtNum(100 * dev, 3)} %` })));
    }
    pi.append(tb);
    const sf = el("div", { class: "factors", id: "r-factors" });
    for (const [k, v] of Object.entries(a.scale_factors)) sf.append(figure(fmtNum(v, 4), k.replace(/_/g, " "), `r-factor-${k}`));
    body.append(el("h3", { text: "Pi groups (deviation: amber > 5 %, red > 15 %)" }), pi,
      el("h3", { text: "Scale factors (full size / scale model)" }), sf);
    body.append(el("h3", { text: "Plots" }), el("div", { class: "plots" }, frequencyPlot(a), radiusPlot(a), yawGainPlot(a)));
    const feas = a.feasibility || [];
    const bad = feas.filter((f) => f.level !== "ok");
    const flist = (items) => el("ul", { class: "feasibility" }, ...items.map((f) =>
      el("li", { class: f.level, "data-code": f.code }, el("span", { class: "code", text: `${f.level} \u00b7 ${plain(f.code)}: ` }), plain(f.message))));
    const feasBox = el("div", { id: "r-feasibility" });
    if (bad.length) feasBox.append(el("h3", { text: `Feasibility: ${bad.length} warning(s)/error(s)` }), flist(bad));
    const okItems = feas.filter((f) => f.level === "ok");
    if (okItems.length) {
      feasBox.append(el("details", {}, el("summary", { text: bad.length ? `${okItems.length} checks pass` : `Feasibility: all ${okItems.length} checks pass` }), flist(okItems)));
    }
    body.insertBefore(feasBox, body.children[1]); // right under the headline figures
    const det = el("details", {}, el("summary", { text: `Assumptions (${a.assumptions.length})` }),
      el("ul", {}, ...a.assumptions.map((x) => el("li", { text: plain(x) }))));
    body.append(det);
  }

  // ---------------------------------------------------------------- SVG charts
  const SVGNS = "http://www.w3.org/2000/svg";
  function svg(tag, attrs, text) {
    const e = document.createElementNS(SVGNS, tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, String(v));
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function niceTicks(lo, hi, n) {
    if (!(hi > lo)) {
      const d = Math.abs(lo) || 1;
      lo -= d * 0.1;
      hi += d * 0.1;
    }
    const raw = (hi - lo) / n;
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 2.5, 5, 10].map((m) => m * mag).find((s) => s >= raw) || raw;
    const start = Math.floor(lo / step) * step;
    const ticks = [];
    for (let k = 0; k < 40; k++) {
      const v = Number((start + k * step).toPrecision(10));
      ticks.push(v);
      if (v >= hi - 1e-12 * Math.abs(hi)) break; // the last tick covers the largest value
    }
    return ticks;
  }

  /** A line chart: series [{xs, ys, cls, name}], null ys break the line. */
  function lineChart(opts) {
    // viewBox units ~ CSS px at the plot's width in the results column (about 700 px at 1280 wide,
    // one plot a row; two a row from 1700 px): text of 12 units stays >= 10 px (app.css)
    const W = 560, H = 270, L = 60, R = 12, T = 12, B = 44;
    const xf = opts.xLog ? Math.log10 : (x) => x;
    const pts = [];
    for (const s of opts.series) s.xs.forEach((x, i) => { if (s.ys[i] !== null && isFinite(s.ys[i])) pts.push([x, s.ys[i]]); });
    const root = svg("svg", { class: "chart", viewBox: `0 0 ${W} ${H}`, role: "img", "aria-label": opts.title, id: opts.id });
    root.append(svg("title", {}, opts.title));
    if (!pts.length) {
      root.append(svg("text", { x: W / 2, y: H / 2, "text-anchor": "middle" }, "no data (unstable at every speed)"));
      return root;
    }
    const xs = pts.map((p) => xf(p[0]));
    let ys = pts.map((p) => p[1]);
    if (opts.marker) ys = ys.concat([opts.marker[1]]);
    const x0 = Math.min(...xs), x1 = Math.max(...xs);
    let yt = niceTicks(Math.min(0, ...ys), Math.max(...ys), 5);
    const y0 = yt[0], y1 = yt[yt.length - 1];
    const px = (x) => L + ((xf(x) - x0) / (x1 - x0 || 1)) * (W - L - R);
    const py = (y) => T + (1 - (y - y0) / (y1 - y0 || 1)) * (H - T - B);
    const xt = opts.xLog
      ? (() => { const t = []; for (let e = Math.floor(x0); e <= Math.ceil(x1); e++) if (e >= x0 - 1e-9 && e <= x1 + 1e-9) t.push(Math.pow(10, e)); return t; })()
      : niceTicks(x0, x1, 6).filter((v) => v >= x0 - 1e-9 && v <= x1 + 1e-9);
    for (const v of yt) {
      root.append(svg("line", { class: "gridline", x1: L, x2: W - R, y1: py(v), y2: py(v) }));
      root.append(svg("text", { x: L - 5, y: py(v) + 4, "text-anchor": "end" }, fmtNum(v, 3)));
    }
    for (const v of xt) {
      root.append(svg("line", { class: "gridline", x1: px(v), x2: px(v), y1: T, y2: H - B }));
      root.append(svg("text", { x: px(v), y: H - B + 16, "text-anchor": "middle" }, fmtNum(v, 3)));
    }
    root.append(svg("line", { class: "axis", x1: L, x2: W - R, y1: H - B, y2: H - B }));
    root.append(svg("line", { class: "axis", x1: L, x2: L, y1: T, y2: H - B }));
    root.append(svg("text", { x: (L + W - R) / 2, y: H - 6, "text-anchor": "middle" }, opts.xLabel));
    root.append(svg("text", { x: 14, y: (T + H - B) / 2, "text-anchor": "middle", transform: `rotate(-90 14 ${(T + H - B) / 2})` }, opts.yLabel));
    for (const s of opts.series) {
      let d = "";
      let pen = false;
      s.xs.forEach((x, i) => {
        const y = s.ys[i];
        if (y === null || !isFinite(y)) { pen = false; return; }
        d += `${pen ? "L" : "M"}${px(x).toFixed(1)},${py(Math.max(y0, Math.min(y1, y))).toFixed(1)}`;
        pen = true;
      });
      if (d) root.append(svg("path", { class: s.cls, d, "data-series": s.name }));
    }
    if (opts.marker) root.append(svg("circle", { class: "marker", cx: px(opts.marker[0]), cy: py(opts.marker[1]), r: 3.5 }));
    return root;
  }

  function legend() {
    return el("span", {}, el("span", { class: "legend-full", text: "\u2014 full size" }), "  ",
      el("span", { class: "legend-model", text: "- - scale model (in full-size terms)" }));
  }

  function frequencyPlot(a) {
    const fr = a.frequency_response;
    const chart = lineChart({
      id: "plot-frequency", title: "Yaw-rate frequency response", xLog: true,
      xLabel: "steer frequency \u03c9 [rad/s] (full size)", yLabel: "|r/\u03b4| [1/s]",
      series: [
        { xs: fr.frequencies_rad_s, ys: fr.full_size.magnitude, cls: "full", name: "full_size" },
        { xs: fr.frequencies_rad_s, ys: fr.scale_model.magnitude, cls: "model", name: "scale_model" },
      ],
    });
    return el("figure", { class: "plot" }, el("figcaption", {}, "Yaw-rate gain vs. frequency ", legend()), chart);
  }

  function radiusPlot(a) {
    const rv = a.radius_vs_speed;
    const abs = (ys) => ys.map((y) => (y === null ? null : Math.abs(y)));
    const rp = a.predicted_full_size_turning_radius_m;
    const kmh = rv.speeds_mps.map((u) => u * 3.6); // full-size speeds in km/h, as the report
    const chart = lineChart({
      id: "plot-radius", title: "Turning radius vs. speed",
      xLabel: `full-size speed [km/h] (steer ${fmtNum(rv.steer_deg, 3)} deg)`, yLabel: "radius [m]",
      series: [
        { xs: kmh, ys: abs(rv.full_size_m), cls: "full", name: "full_size" },
        { xs: kmh, ys: abs(rv.predicted_from_scale_model_m), cls: "model", name: "scale_model" },
      ],
      marker: rp === null ? null : [rv.test_speed_mps * 3.6, Math.abs(rp)],
    });
    return el("figure", { class: "plot" }, el("figcaption", {}, "Steady-state radius vs. speed ", legend()), chart);
  }

  function yawGainPlot(a) {
    const rv = a.radius_vs_speed;
    const kmh = rv.speeds_mps.map((u) => u * 3.6);
    const at = rv.speeds_mps.indexOf(rv.test_speed_mps);
    const g = at < 0 ? null : rv.yaw_gain_full_size_per_s[at];
    const chart = lineChart({
      id: "plot-yaw-gain", title: "Steady-state yaw-rate gain vs. speed",
      xLabel: `full-size speed [km/h] (steer ${fmtNum(rv.steer_deg, 3)} deg)`, yLabel: "r/\u03b4 [1/s]",
      series: [
        { xs: kmh, ys: rv.yaw_gain_full_size_per_s, cls: "full", name: "full_size" },
        { xs: kmh, ys: rv.yaw_gain_predicted_from_scale_model_per_s, cls: "model", name: "scale_model" },
      ],
      marker: g === null || g === undefined ? null : [rv.test_speed_mps * 3.6, g],
    });
    return el("figure", { class: "plot" }, el("figcaption", {}, "Steady-state yaw-rate gain vs. speed ", legend()), chart);
  }

  // ---------------------------------------------------------------- open, create, save
  async function openConfig(id, opts) {
    opts = opts || {};
    const seq = ++S.openSeq;
    const r = await api("GET", `/api/v1/configurations/${encodeURIComponent(id)}`);
    if (seq !== S.openSeq) return false;
    if (r.status !== 200) {
      $("form-error").textContent = `could not open ${id}: ${detailText(r.data && r.data.detail)}`;
      return false;
    }
    if (opts.onlyIfClean && S.dirty) return false; // the user started editing meanwhile
    loadStored(r.data);
    if (!opts.quiet) banner("");
    return true;
  }

  function loadStored(data) {
    S.id = data.id;
    S.revision = data.revision;
    S.storedRevision = data.revision;
    S.doc = stripServer(data);
    S.baseline = JSON.stringify(S.doc);
    S.dirty = false;
    $("conflict").hidden = true;
    renderForm();
    if (location.hash !== `#config=${data.id}`) history.replaceState(null, "", `#config=${data.id}`);
    if (window.pibrickScene) window.pibrickScene.show(data.id, data.revision); // the scene shows this configuration
    refreshRevisions();
    renderDownloads();
    highlightList();
    scheduleAnalysis(0);
  }

  async function createFromPreset() {
    const preset = $("preset-select").value;
    const wasDirty = S.dirty;
    const r = await api("POST", "/api/v1/configurations", { preset });
    if (r.status !== 201) {
      $("form-error").textContent = `could not create from preset ${preset}: ${detailText(r.data && r.data.detail)}`;
      return;
    }
    loadStored(r.data);
    banner(`Created "${r.data.name}" from preset ${preset} (revision 1).` + (wasDirty ? " Unsaved edits of the previous configuration were discarded." : ""));
    refreshList();
    $("f-name").focus();
  }

  async function save(ifMatch) {
    if (!S.doc) return;
    if (Object.keys(S.clientErrors).length) {
      $("save-state").textContent = "Not saved: fix the marked fields first.";
      return;
    }
    S.saving = true;
    $("save-state").textContent = "Saving\u2026";
    let r;
    try {
      r = await api("PUT", `/api/v1/configurations/${encodeURIComponent(S.id)}`, S.doc, { "If-Match": String(ifMatch || S.revision) });
    } finally {
      S.saving = false;
    }
    if (r.status === 200) {
      loadStored(r.data);
      $("save-state").textContent = `Saved revision ${r.data.revision} at ${now()}.`;
      refreshList();
    } else if (r.status === 412) {
      showConflict(r.data.detail && r.data.detail.current_revision);
      $("save-state").textContent = "Not saved: revision conflict.";
    } else if (r.status === 422) {
      showErrors(r.data.detail);
      $("save-state").textContent = "Not saved: the configuration is not valid (see the marked fields).";
    } else {
      $("save-state").textContent = `Not saved (${r.status}): ${detailText(r.data && r.data.detail)}`;
    }
  }

  function showConflict(current) {
    S.storedRevision = current;
    $("banner").hidden = true; // one banner at a conflict: this one
    $("conflict-text").textContent =
      `Not saved: revision ${current} of this configuration was saved elsewhere (the 3D scene or another browser) ` +
      `after revision ${S.revision}, which your edits are based on. Reload revision ${current} (your edits are lost) ` +
      `or save your edits over it as revision ${current + 1}.`;
    $("conflict-changes").replaceChildren();
    $("conflict").hidden = false;
    $("conflict-reload").focus();
    showOtherChange(S.id, S.revision, current);
  }

  /** path -> value of every leaf of a document ("modules.1.station_m" -> 3). */
  function leaves(obj, prefix, out) {
    out = out || {};
    if (obj !== null && typeof obj === "object") {
      for (const [k, v] of Object.entries(obj)) leaves(v, prefix ? `${prefix}.${k}` : k, out);
    } else out[prefix] = obj;
    return out;
  }

  /** The conflict view lists what the other change was (revision `base` -> `current`) and who saved it. */
  async function showOtherChange(id, base, current) {
    const url = `/api/v1/configurations/${encodeURIComponent(id)}`;
    const [a, b, revs] = await Promise.all([api("GET", `${url}?revision=${base}`), api("GET", `${url}?revision=${current}`),
      api("GET", `${url}/revisions`)]);
    if (a.status !== 200 || b.status !== 200 || id !== S.id) return;
    const before = leaves(stripServer(a.data)), after = leaves(stripServer(b.data));
    const ul = $("conflict-changes");
    const show = (v, path) => (v === undefined ? "(none)" : displayValue(v, path));
    const where = (path) => plain(path.replace(/\.(\d+)(?=\.|$)/g, "[$1]"));
    const changed = Object.keys(Object.assign({}, before, after)).filter((k) => before[k] !== after[k]);
    for (const k of changed.slice(0, 12)) {
      ul.append(el("li", { "data-path": k, text: `${where(k)}: ${show(before[k], k)} \u2192 ${show(after[k], k)}` }));
    }
    if (changed.length > 12) ul.append(el("li", { text: `\u2026 and ${changed.length - 12} more changes` }));
    if (!changed.length) ul.append(el("li", { text: "no change of the values (saved again unchanged)" }));
    const authors = revs.status === 200
      ? [...new Set(revs.data.filter((r) => r.revision > base && r.revision <= current).map((r) => r.author || "someone without a user name"))]
      : [];
    $("conflict-who").textContent = `What changed from revision ${base} to ${current}` +
      (authors.length ? `, saved by ${authors.join(", ")}:` : ":");
  }

  async function saveAsNew() {
    if (!S.doc || Object.keys(S.clientErrors).length) return;
    const r = await api("POST", "/api/v1/configurations", S.doc);
    if (r.status === 201) {
      loadStored(r.data);
      banner(`Saved as a new configuration "${r.data.name}" (revision 1).`);
      refreshList();
    } else if (r.status === 422) {
      showErrors(r.data.detail);
    } else {
      $("save-state").textContent = `Not saved (${r.status}): ${detailText(r.data && r.data.detail)}`;
    }
  }

  // ---------------------------------------------------------------- lists
  let listTimer = null;
  async function refreshList() {
    const q = $("config-search").value.trim();
    const url = "/api/v1/configurations?limit=50" + (q ? `&search=${encodeURIComponent(q)}` : "");
    const r = await api("GET", url);
    const ul = $("config-list");
    ul.replaceChildren();
    if (r.status !== 200) return;
    if (!r.data.length) ul.append(el("li", { class: "note", text: q ? `No configuration matches "${q}".` : "No saved configurations yet." }));
    for (const c of r.data) {
      ul.append(el("li", { "data-id": c.id },
        el("button", { type: "button", class: "link-button", onclick: () => openConfig(c.id), text: c.name, "aria-label": `Open ${c.name}` }),
        el("span", { class: "meta", text: `revision ${c.revision} \u00b7 ${c.updated_at.replace("T", " ").slice(0, 19)}` })));
    }
    highlightList();
  }
  function highlightList() {
    for (const li of document.querySelectorAll("#config-list li[data-id]")) li.classList.toggle("current", li.dataset.id === S.id);
  }

  async function refreshRevisions() {
    const ul = $("revision-list");
    if (!S.id) return;
    const id = S.id;
    const r = await api("GET", `/api/v1/configurations/${encodeURIComponent(id)}/revisions`);
    if (r.status !== 200 || id !== S.id) return;
    ul.replaceChildren();
    for (const rev of r.data.slice().reverse()) {
      const current = rev.revision === S.revision;
      ul.append(el("li", { class: current ? "current" : null },
        current ? el("strong", { text: `revision ${rev.revision} (open)` })
          : el("button", { type: "button", class: "link-button", onclick: () => loadRevision(rev.revision), text: `revision ${rev.revision}`,
            "aria-label": `Load revision ${rev.revision} into the form` }),
        el("span", { class: "meta", text: `${rev.name} \u00b7 ${rev.created_at.replace("T", " ").slice(0, 19)}` +
          (rev.author ? ` \u00b7 saved by ${rev.author}` : "") })));
    }
  }

  async function loadRevision(n) {
    const r = await api("GET", `/api/v1/configurations/${encodeURIComponent(S.id)}?revision=${n}`);
    if (r.status !== 200) return;
    S.doc = stripServer(r.data);
    renderForm();
    markDirty();
    scheduleAnalysis(0);
    banner(`Loaded revision ${n} into the form; save to make it the newest revision (${S.revision + 1}).`);
  }

  // ---------------------------------------------------------------- downloads (from OpenAPI)
  async function loadArtefacts() {
    const r = await api("GET", "/openapi.json");
    if (r.status !== 200) return;
    const out = [];
    for (const [path, item] of Object.entries(r.data.paths || {})) {
      const m = /^\/api\/v1\/configurations\/\{config_id\}\/([^/{}]+)$/.exec(path);
      if (!m || !item.get || !(item.get.tags || []).includes("artefacts")) continue;
      const ok = (item.get.responses || {})["200"] || {};
      const media = Object.keys(ok.content || {})[0] || "";
      out.push({ name: m[1], summary: item.get.summary || "", media });
    }
    S.artefacts = out;
    renderDownloads();
  }

  function renderDownloads() {
    const ul = $("downloads");
    ul.replaceChildren();
    if (!S.id) return;
    $("downloads-note").textContent = S.dirty
      ? `Downloads are of the saved revision ${S.revision}, not of your unsaved edits.`
      : `Artefacts of revision ${S.revision}:`;
    for (const a of S.artefacts) {
      const href = `/api/v1/configurations/${encodeURIComponent(S.id)}/${a.name}?revision=${S.revision}`;
      ul.append(el("li", {}, el("a", { href, download: a.name.includes(".") ? a.name : null, "data-artefact": a.name,
        "data-media-type": a.media, title: `${a.summary} (${a.media})`, text: a.name })));
    }
  }

  // ---------------------------------------------------------------- staying in step
  async function poll() {
    if (!S.id || S.pollInFlight || S.saving || document.hidden) return;
    S.pollInFlight = true;
    const id = S.id;
    const t0 = performance.now();
    try {
      const r = await api("GET", `/api/v1/configurations/${encodeURIComponent(id)}/revision`);
      const dt = performance.now() - t0;
      S.pollTimes.push(dt);
      if (S.pollTimes.length > 100) S.pollTimes.shift();
      if (id !== S.id || S.saving) return;
      if (r.status === 404 || r.status === 410) {
        if (r.status === 404) banner("This configuration was deleted on the server.");
        else if ($("banner").hidden || $("banner").dataset.deleted !== id) {
          banner("This configuration was deleted on the server; its revisions are kept.",
            [["Restore it", async () => { await api("POST", `/api/v1/configurations/${encodeURIComponent(id)}/restore`); openConfig(id); refreshList(); }]]);
          $("banner").dataset.deleted = id;
        }
        return;
      }
      if (r.status !== 200) return;
      const rev = r.data.revision;
      if (rev !== S.revision && rev !== S.storedRevision) {
        S.storedRevision = rev;
        if (!S.dirty && (await openConfig(id, { quiet: true, onlyIfClean: true }))) {
          banner(`Updated to revision ${rev}, saved elsewhere at ${now()}.`);
          refreshList(); // the saved list shows the new revision too
        } else if (id === S.id && S.revision !== rev) {
          banner(`Revision ${rev} was saved elsewhere; your unsaved edits are based on revision ${S.revision}.`,
            [[`Reload revision ${rev} (discard my edits)`, () => openConfig(id)]]);
        }
      } else if (rev === S.revision && S.storedRevision !== rev) {
        S.storedRevision = rev;
      }
      const sorted = S.pollTimes.slice().sort((x, y) => x - y);
      const med = sorted[Math.floor(sorted.length / 2)];
      $("sync-state").textContent = `In step with the server: checks revision every ${POLL_MS} ms ` +
        `(round trip median ${med.toFixed(1)} ms over ${sorted.length}); last check ${now()}.`;
    } catch (err) {
      // a failed poll is retried on the next tick (server restart, network hiccup)
    } finally {
      S.pollInFlight = false;
    }
  }

  // ---------------------------------------------------------------- wiring
  function init() {
    const form = $("config-form");
    form.addEventListener("input", onFieldInput);
    form.addEventListener("change", (e) => { if (e.target.tagName === "SELECT" && e.target.dataset.path) onFieldInput(e); });
    form.addEventListener("keydown", (e) => {
      if (e.key === "Enter" && e.target.tagName === "INPUT") {
        e.preventDefault(); // Enter in a field updates the results; saving is the Save button
        scheduleAnalysis(0);
      }
    });
    form.addEventListener("submit", (e) => { e.preventDefault(); save(); });
    $("modules").addEventListener("click", (e) => {
      const b = e.target.closest("button[data-action]");
      if (b) moduleAction(b.dataset.action, Number(b.dataset.index));
    });
    $("add-module").addEventListener("click", addModule);
    $("save-as-new").addEventListener("click", saveAsNew);
    $("discard").addEventListener("click", () => S.id && openConfig(S.id));
    $("create-from-preset").addEventListener("click", createFromPreset);
    $("conflict-reload").addEventListener("click", () => openConfig(S.id));
    $("conflict-overwrite").addEventListener("click", () => { $("conflict").hidden = true; save(S.storedRevision); });
    $("config-search").addEventListener("input", () => { clearTimeout(listTimer); listTimer = setTimeout(refreshList, 200); });
    window.addEventListener("hashchange", () => {
      const m = /^#config=([A-Za-z0-9_-]+)$/.exec(location.hash);
      if (m && m[1] !== S.id) openConfig(m[1]);
    });
    updateState();
    refreshList();
    loadArtefacts();
    const m = /^#config=([A-Za-z0-9_-]+)$/.exec(location.hash);
    if (m) openConfig(m[1]);
    setInterval(poll, POLL_MS);
    document.body.dataset.ready = "1";
  }

  init();
})();
