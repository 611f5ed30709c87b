// Lighting Explorer: colour changes composed in the page (the server side is explorer/web/session/tint.py).
//
// The server sends each view's term weights W once per geometry (a binary websocket message on
// the topic "explorer.weights"); a colour change then brings only the term colours C (the state's
// `tint`).  This page multiplies and adds — E = Σ_t W_t·C_t per pixel — and applies the display
// mapping of Frame.to_uint8 (explorer/renderer/frame.py: clamp, extended Reinhard with the white
// point W = max(1, largest covered value) or exposure's fixed W = 4, sRGB, tone map then sRGB),
// the magenta of clipped pixels and the |Δ| heat map
// (explorer/export/compose.py: nice_scale, the colour table sent with the weights).  Every cosine,
// lobe and attenuation is in W: nothing of the lighting is computed here.
//
// The composed picture is a <canvas> over the view's <img> (pointer events pass through to the
// img); it is shown while the newest tint is newer than the newest image (`img_seq`).
//
// Two paths compute the same pixels: on a GPU, static/tint_gl.js (the same formulas as WebGL2
// shaders; W on the GPU once per geometry, C per change), else — no WebGL2, WebGL2 drawn on the
// CPU (SwiftShader: slower than these loops), its context lost, a shader that does not compile —
// the functions below, into a 2D canvas (said once in the console).  `window.explorerTint.path`
// says which is live: "webgl2" or "2d".
(function () {
  "use strict";
  const TOPIC = "explorer.weights";
  const SRGB = { threshold: 0.0031308, slope: 12.92, gamma: 2.4, offset: 0.055 };   // frame.py
  const CLIPPING = ["clamp", "srgb"];
  let held = null;          // the weights: {wid, width, height, covered, heat, clip, views: {slot: {terms, w}}}
  let shownSeq = -1;        // the seq of the tint the canvases show
  let session = null;
  let gpu = null;           // the WebGL2 composer (static/tint_gl.js) while it works
  let tried = false;        // whether the page has tried to make one
  let fellBack = false;     // whether it has given up on it (and said why)
  // `enabled = false` (a benchmark's A/B switch): hold no weights, so every change comes as images
  const stats = { weights: 0, composed: 0, lastMs: 0, enabled: true };
  window.explorerTint = stats;                       // read by the browser tests and benchmarks
  stats.recompose = () => compose(stats.last);       // (to time the composition alone)
  stats.path = "2d";

  function startGPU() {                     // once, with the first weights (a follower never)
    if (tried) return;
    tried = true;
    try {
      if (!window.explorerTintGL) throw new Error("static/tint_gl.js is not loaded");
      gpu = window.explorerTintGL.create({ SRGB, EXPOSURE_WHITE }, (why) => fallBack(why, true));
      stats.path = "webgl2";
    } catch (error) {
      fallBack(error.message, false);
    }
  }

  function fallBack(why, again) {           // the 2D path from now on; `again`: show the last tint anew
    if (fellBack) return;                            // said once
    fellBack = true;
    gpu = null;
    stats.path = "2d";
    console.warn(`Lighting Explorer composes colour changes on a 2D canvas: ${why}`);
    if (again && stats.last) compose(stats.last);
  }

  const trame = () => (window.trame && window.trame.state ? window.trame : null);

  // --- the weights ------------------------------------------------------------------------------
  let halfTable = null;     // float16 bit pattern → value (decoding the format, once)
  function halfs() {
    if (halfTable) return halfTable;
    halfTable = new Float32Array(65536);
    for (let h = 0; h < 65536; h++) {
      const sign = h & 0x8000 ? -1 : 1, exp = (h >> 10) & 0x1f, frac = h & 0x3ff;
      halfTable[h] = sign * (exp === 0 ? frac * 2 ** -24
        : exp === 31 ? (frac ? NaN : Infinity) : (1 + frac / 1024) * 2 ** (exp - 15));
    }
    return halfTable;
  }

  function floats(bytes, dtype) {
    const copy = bytes.slice().buffer;               // aligned
    if (dtype === "float32") return new Float32Array(copy);
    if (typeof Float16Array === "function") return new Float32Array(new Float16Array(copy));   // native
    const bits = new Uint16Array(copy), table = halfs(), out = new Float32Array(bits.length);
    for (let i = 0; i < bits.length; i++) out[i] = table[bits[i]];
    return out;
  }

  function onWeights(args) {
    const m = args && args[0];
    if (!m || !m.views || !stats.enabled) return;
    const t0 = performance.now(), bits = m.mask, n = m.width * m.height;
    let count = 0;
    for (let i = 0; i < n; i++) count += (bits[i >> 3] >> (7 - (i & 7))) & 1;
    const covered = new Uint32Array(count);              // the covered pixels, in order
    for (let i = 0, j = 0; i < n; i++) if ((bits[i >> 3] >> (7 - (i & 7))) & 1) covered[j++] = i;
    const views = {};
    for (const [slot, v] of Object.entries(m.views)) {   // W of the covered pixels, term by term
      const w = floats(v.w, v.dtype);
      if (w.length !== v.terms * count) return;            // not a message of this page's making
      const rgba = new Uint8ClampedArray(4 * n);
      for (let i = 3; i < rgba.length; i += 4) rgba[i] = 255;   // the background: opaque black
      views[slot] = { terms: v.terms, w, e: [0, 1, 2].map(() => new Float32Array(count)),
                      image: new ImageData(rgba, m.width, m.height) };
    }
    const diff = new Uint8ClampedArray(4 * n);
    for (let i = 3; i < diff.length; i += 4) diff[i] = 255;
    held = { wid: m.wid, width: m.width, height: m.height, covered, views,
             heat: new Uint8Array(m.heat.slice().buffer), clip: m.clip,
             diff: new ImageData(diff, m.width, m.height) };
    startGPU();
    try {
      if (gpu) gpu.load(held);                           // W to the GPU, once per geometry
    } catch (error) {
      fallBack(error.message, false);
    }
    stats.weights += 1;
    stats.decodeMs = performance.now() - t0;
    const t = trame();
    if (t) t.trigger("weights_held", [m.wid]);
  }

  function subscribe() {             // (again after a reconnect: the session object changes)
    const t = trame(), role = document.documentElement.dataset.role;
    if (!t || !role || role === "follower") return;      // a follower is sent images only
    const s = t.client && t.client.getConnection && t.client.getConnection()
      && t.client.getConnection().getSession();
    if (s && s !== session) {
      session = s;
      held = null;
      s.subscribe(TOPIC, onWeights);
      t.trigger("weights_missing");                      // this page holds none yet: send them
    }
  }

  // --- composing ----------------------------------------------------------------------------------
  function radiance(v, colors) {           // E = Σ_t W_t·C_t on the covered pixels: R, G, B planes
    const m = held.covered.length, terms = v.terms, w = v.w, [r, g, b] = v.e;
    const cr = new Float32Array(terms), cg = new Float32Array(terms), cb = new Float32Array(terms);
    for (let t = 0; t < terms; t++) { cr[t] = colors[3 * t]; cg[t] = colors[3 * t + 1]; cb[t] = colors[3 * t + 2]; }
    for (let j = 0; j < m; j++) {
      let er = 0, eg = 0, eb = 0;
      for (let t = 0, o = j; t < terms; t++, o += m) {
        const x = w[o];
        er += x * cr[t]; eg += x * cg[t]; eb += x * cb[t];
      }
      r[j] = er; g[j] = eg; b[j] = eb;
    }
    return v.e;
  }

  // the display mappings of Frame.to_uint8 for one channel: linear E → an 8-bit code
  const clampCode = (x) => (x >= 1 ? 255 : x > 0 ? Math.round(255 * x) : 0);
  const srgbCode = (x) => (x >= 1 ? 255 : x > 0 ? Math.round(255 * (x <= SRGB.threshold ? SRGB.slope * x
    : (1 + SRGB.offset) * Math.pow(x, 1 / SRGB.gamma) - SRGB.offset)) : 0);
  const reinhardValue = (w2) => (x) => (x > 0 ? x * (1 + x / w2) / (1 + x) : 0);
  const reinhard = (w2) => { const f = reinhardValue(w2); return (x) => clampCode(f(x)); };
  const EXPOSURE_WHITE = 4;                 // frame.EXPOSURE_WHITE: "exposure" maps E = 4 to 255

  const marking = (mode, markClipped) => markClipped && CLIPPING.includes(mode);   // a display that clips

  function display(v, mode, markClipped) {   // Frame.to_uint8 (+ the clipped marking) into v.image
    const covered = held.covered, m = covered.length, out = v.image.data, [r, g, b] = v.e;
    const mark = marking(mode, markClipped), clip = held.clip;
    let code = mode === "srgb" ? srgbCode : clampCode;
    if (mode === "exposure") code = reinhard(EXPOSURE_WHITE * EXPOSURE_WHITE);
    if (mode === "tonemap" || mode === "tonemap-srgb") {
      let white = 1;                                      // W = max(1, the largest covered value)
      for (let j = 0; j < m; j++) white = Math.max(white, r[j], g[j], b[j]);
      const f = reinhardValue(white * white);
      code = mode === "tonemap" ? (x) => clampCode(f(x)) : (x) => srgbCode(f(x));
    }
    for (let j = 0; j < m; j++) {
      const k = 4 * covered[j], x = r[j], y = g[j], z = b[j];
      if (mark && (x > 1 || y > 1 || z > 1)) {
        out[k] = clip[0]; out[k + 1] = clip[1]; out[k + 2] = clip[2];
      } else {
        out[k] = code(x); out[k + 1] = code(y); out[k + 2] = code(z);
      }
    }
    return v.image;
  }

  function niceScale(largest) {             // compose.nice_scale
    if (!isFinite(largest) || largest <= 0) return 0.01;
    const exponent = Math.floor(Math.log10(largest));
    for (const m of [1, 2, 2.5, 5, 10]) {
      const value = Number((m * 10 ** exponent).toPrecision(12));
      if (value >= largest * (1 - 1e-12)) return value;
    }
    return 10 ** (exponent + 1);
  }

  function heat(a, b) {                     // |a − b|, largest over R, G, B, through the colour table
    const covered = held.covered, m = covered.length, d = new Float32Array(m), out = held.diff.data;
    let largest = 0;
    for (let j = 0; j < m; j++) {
      d[j] = Math.max(Math.abs(a[0][j] - b[0][j]), Math.abs(a[1][j] - b[1][j]), Math.abs(a[2][j] - b[2][j]));
      if (d[j] > largest) largest = d[j];
    }
    const top = niceScale(largest);
    for (let j = 0; j < m; j++) {
      const k = 3 * Math.min(255, Math.max(0, Math.round(d[j] / top * 255))), o = 4 * covered[j];
      out[o] = held.heat[k]; out[o + 1] = held.heat[k + 1]; out[o + 2] = held.heat[k + 2];
    }
    return held.diff;
  }

  function paint(id, image) {                // an ImageData (2D path) or tint_gl.js's canvas
    const canvas = document.getElementById(id);
    if (!canvas) return;
    if (canvas.width !== image.width || canvas.height !== image.height) {
      canvas.width = image.width; canvas.height = image.height;
    }
    const context = canvas.getContext("2d");
    if (image instanceof ImageData) context.putImageData(image, 0, 0);
    else context.drawImage(image, 0, 0);
    canvas.hidden = false;
  }

  function composeGPU(tint, slots) {         // the WebGL2 path; false if it failed (then 2D)
    try {
      for (const s of slots) {
        paint("cv-" + s, gpu.view(held, s, tint.views[s], tint.display, marking(tint.display, tint.clipped)));
      }
      if (tint.diff && tint.views.a && tint.views.b) paint("cv-diff", gpu.heat(held, "a", "b"));
      return true;
    } catch (error) {
      fallBack(error.message, false);
      return false;
    }
  }

  function composeCPU(tint, slots) {         // the 2D path
    const e = {};
    for (const s of slots) {
      e[s] = radiance(held.views[s], tint.views[s]);
      paint("cv-" + s, display(held.views[s], tint.display, tint.clipped));
    }
    if (tint.diff && e.a && e.b) paint("cv-diff", heat(e.a, e.b));
  }

  function compose(tint) {
    const t = trame();
    if (!t || !tint || document.documentElement.dataset.role === "follower") return;   // images only
    const slots = Object.keys(tint.views);
    if (!stats.enabled) held = null;
    if (!held || held.wid !== tint.wid || slots.some((s) => !held.views[s]
        || held.views[s].terms * 3 !== tint.views[s].length)) {
      t.trigger("weights_missing");          // a new tab, a reconnect: the server sends images
      return;
    }
    const t0 = performance.now();
    if (!(gpu && composeGPU(tint, slots))) composeCPU(tint, slots);
    shownSeq = tint.seq;
    stats.last = tint;
    stats.composed += 1;
    stats.lastMs = performance.now() - t0;
    document.dispatchEvent(new CustomEvent("explorer-composed", { detail: { seq: tint.seq, ms: stats.lastMs } }));
    for (const s of slots) {
      const note = document.getElementById("page-time-" + s);
      if (note) note.textContent = `composed in the page from the weights W: ${stats.lastMs.toFixed(1)} ms (both views)`;
    }
  }

  function images(seq) {                     // a newer image than the tint: the <img> shows
    if (!(seq > shownSeq)) return;
    for (const c of document.querySelectorAll(".view-canvas")) c.hidden = true;
    for (const note of document.querySelectorAll(".page-time")) note.textContent = "";
  }

  const start = setInterval(() => {
    const t = trame();
    if (!t) return;
    clearInterval(start);
    t.state.watch(["tint"], compose);
    t.state.watch(["img_seq"], images);
    subscribe();
    setInterval(subscribe, 1000);
  }, 50);
})();
