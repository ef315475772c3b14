/* pibrick configurator: DOM and API helpers shared by app.js and the panels (optimise.js,
 * runs.js, trailer.js). Plain JS, no build step; loaded first. Exposes window.pibrickDom.
 */
(function () {
  "use strict";

  /** el("td", {class: "num", text: "1.0", onclick: f}, child, ...): an element; null/false attrs are left out. */
  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v === null || v === undefined || v === false) continue;
      if (k === "class") e.className = v;
      else if (k === "text") e.textContent = v;
      else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
      else e.setAttribute(k, v === true ? "" : String(v));
    }
    for (const c of children) {
      if (c === null || c === undefined) continue;
      e.append(c instanceof Node ? c : document.createTextNode(String(c)));
    }
    return e;
  }

  /** fetch with a JSON body; headers may carry `signal` (an AbortSignal). -> {status, ok, data, headers} */
  async function api(method, url, body, headers) {
    const opts = { method, headers: Object.assign({ Accept: "application/json" }, headers || {}) };
    if (body !== undefined) {
      opts.headers["Content-Type"] = "application/json";
      opts.body = JSON.stringify(body);
    }
    if (headers && headers.signal) {
      opts.signal = headers.signal;
      delete opts.headers.signal;
    }
    const r = await fetch(url, opts);
    if (r.status === 401 && window.pibrickSession) window.pibrickSession.required();
    const ct = r.headers.get("content-type") || "";
    const data = ct.includes("json") ? await r.json() : await r.text();
    return { status: r.status, ok: r.ok, data, headers: r.headers };
  }

  // ------------------------------------------------------------ messages in the form's words
  let labelCache = null;
  /** field name (last part of a path: "mass_kg") -> the form's label ("Mass [kg]"). */
  function labels() {
    if (labelCache) return labelCache;
    const map = {};
    try {
      const cfg = JSON.parse(document.body.dataset.config || "{}");
      for (const f of cfg.moduleFields || []) map[f.path] = f.label;
    } catch (err) { /* no page configuration: plain words only */ }
    for (const input of document.querySelectorAll("input[data-path], select[data-path]")) {
      const lab = document.querySelector(`label[for="${input.id}"]`);
      if (lab) map[input.dataset.path] = map[input.dataset.path.split(".").pop()] = lab.textContent.trim();
    }
    labelCache = map;
    return map;
  }

  const words = (id) => id.replace(/_/g, " ");
  const labelOf = (path) => labels()[path] || labels()[path.split(".").pop()] || words(path.split(".").pop());
  const FILE = /[\w-]+\.(?:md|py|j2|csv|json|ldr|mpd)\b/;
  const CODEISH = /[\w-]+\.(?:md|py|j2|csv|json)\b|\bpibrick\.[\w.]+|(?<![\w/])(?:core|server|web|templates|docs|tests)\/[\w./-]*|\b[a-z]+_[a-z_]+\.[A-Z_]{3,}\b/;

  /** A message of the server or the core in the engineer's words: module and field as the form
   * names them ("modules[2].station_m" -> "module 3 Station [m]"), the test manoeuvres by number,
   * kinds and codes in words, and no file, module or code identifier (a citation in brackets is
   * left out, a code constant becomes words). */
  function plain(msg) {
    if (msg === null || msg === undefined) return "";
    let t = String(msg);
    // citations in brackets: "(a data file, section 3)", "(pibrick.core.x)"
    t = t.replace(/\s*\((?:[^()]|\([^()]*\))*\)/g, (m) => (CODEISH.test(m) ? "" : m));
    t = t.replace(/[;,]?\s*(?:see|from|in|per)\s+(?:the\s+)?[\w-]+\.(?:md|py)\b(?:\s+section\s+[\d.]+)?/gi, "");
    t = t.replace(/\b([a-z]+(?:_[a-z]+)+)\.([A-Z][A-Z_]{2,})\b/g, (m, mod, c) => `the ${words(c).toLowerCase()} of the ${words(mod)}`);
    t = t.replace(/\bpibrick(?:\.[a-z_]+)+/g, "pibrick");
    t = t.replace(/(?<![\w/])(?:core|server|web|templates|docs|tests)\/[\w./-]*/g, "the documentation");
    t = t.replace(new RegExp(FILE.source, "g"), (m) => (m === "configuration.json" ? m : "the documentation"));
    t = t.replace(/\btest_cases\[(\d+)\](?:\.(\w+))?/g, (m, i, f) =>
      `test manoeuvre ${Number(i) + 1} of the configuration${f ? ` (${labelOf(f)})` : ""}`);
    t = t.replace(/\bmodules\[(\d+)\](?:\.(\w+))?/g, (m, i, f) => `module ${Number(i) + 1}${f ? ` ${labelOf(f)}` : ""}`);
    t = t.replace(/\b(truck|trailer)\.(\w+)/g, (m, _o, f) => labelOf(f));
    t = t.replace(/\b[a-z]{2,}(?:_[a-z0-9]{2,})+\b/g, (m) => (labels()[m] ? labels()[m] : words(m)));
    // a full-size speed in a sentence, in km/h with m/s beside
    t = t.replace(/(?<![\w.])(\d+(?:\.\d+)?) m\/s full[ -]size/g, (m, v) => `${speedFull(Number(v))} full size`);
    return t.replace(/\s{2,}/g, " ").replace(/\s+([,.;:])/g, "$1").trim();
  }

  /** The server's `detail` as text: pydantic error lists as "field: message" joined by `sep`,
   * in the form's words (:func:`plain`). */
  function detailText(detail, sep) {
    if (Array.isArray(detail)) {
      return detail.map((d) => {
        if (!d || typeof d !== "object") return plain(String(d));
        const loc = (d.loc || []).filter((p) => !["body", "query", "path", "configuration"].includes(p));
        const where = loc.length ? plain(loc.map((p, i) => (typeof p === "number" ? `[${p}]` : (i ? "." : "") + p)).join("")) : "";
        return where && d.msg ? `${where}: ${plain(d.msg)}` : plain(d.msg || JSON.stringify(d));
      }).join(sep === undefined ? "; " : sep);
    }
    if (detail && typeof detail === "object") return plain(detail.msg || JSON.stringify(detail));
    return detail === undefined || detail === null ? "" : plain(String(detail));
  }

  /** A number with `digits` significant digits (default 4), exponent form outside 1e-3..1e6; "–" if not finite. */
  function num(x, digits) {
    if (x === null || x === undefined || !isFinite(x)) return "\u2013";
    const d = digits || 4;
    const a = Math.abs(x);
    if (a !== 0 && (a >= 1e6 || a < 1e-3)) return x.toExponential(d - 1);
    return Number(x.toPrecision(d)).toString();
  }

  /** Deviation colour class, the same bands everywhere (page, panels): <= 5 % ok, <= 15 % amber, else red. */
  function devClass(dev) {
    if (dev === null || dev === undefined || !isFinite(dev)) return "";
    const a = Math.abs(dev);
    return a > 0.15 ? "dev-red" : a > 0.05 ? "dev-amber" : "dev-ok";
  }

  /** A full-size speed: km/h with m/s beside, "18.0 km/h (5.00 m/s)". */
  function speedFull(mps) {
    return mps !== null && mps !== undefined && isFinite(mps) ? `${(mps * 3.6).toFixed(1)} km/h (${mps.toFixed(2)} m/s)` : "\u2013";
  }

  window.pibrickDom = { el, api, detailText, num, devClass, plain, speedFull };
})();
