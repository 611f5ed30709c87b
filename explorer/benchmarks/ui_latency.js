// Lighting Explorer: what the latency benchmark sees (explorer/benchmarks/ui_latency.py).
//
// Installed before the page's own scripts (Playwright's add_init_script); every time is the page's
// performance.now() clock.
// - The input: each trusted keydown and pointer event with its timeStamp (when the browser took
//   it in), from capturing listeners on the window, which run before any of the page's.
// - What each view shows: the composed <canvas> (its 2D context's putImageData and drawImage
//   wrapped, for the canvases cv-a and cv-b) or, while that canvas is hidden, the <img> (a new
//   src, once decoded).  Each change is logged with the time its content was made (`madeAt`: the
//   draw, or the src being set), the scene it shows (`seq`: the page state's sequence number
//   then, shown_seq for an image, scene_seq for a composed colour) and is stamped `painted` at
//   the second animation frame after it: by then the frame holding it has been shown.
// - measure(type, full, timeout, seq, sinceArm): from the first input of `type` after arm()
//   until both views are painted with content made after that input (since arm() if `sinceArm`:
//   a drag's last camera may be shown before the release) of a scene numbered `seq` or later
//   (any, if null: a frame of an older scene arriving late is not the input's), and until both
//   are painted so at `full` pixels wide.
// - The stages of a change (the first paint's): input → the page's websocket send (the page's
//   handling) → received by the server → sent by it (the frame's or tint's `served`: [received,
//   sent] in epoch ms, the server's clock, the same machine's) → the first message arriving after
//   that → the view's new content made (decoded, composed) → painted.  The websocket is wrapped
//   (a subclass) to stamp each send and each message's arrival.
// Nothing here listens to the page's own signals about its frames (explorer-composed, img_seq).
(function () {
  "use strict";
  const VIEWS = ["a", "b"];
  const probe = { input: [], shown: { a: [], b: [] }, since: 0, waiting: [], sent: [], arrived: [] };
  window.explorerLatency = probe;
  const views = {};
  for (const v of VIEWS) {
    views[v] = { drawn: { madeAt: -1, seq: null }, img: { madeAt: -1, width: 0, seq: null }, last: null };
  }

  // --- the input --------------------------------------------------------------------------------
  for (const type of ["keydown", "pointerdown", "pointermove", "pointerup"]) {
    window.addEventListener(type, (e) => { if (e.isTrusted) probe.input.push({ type, t: e.timeStamp }); },
                            { capture: true, passive: true });
  }

  // --- the transport -----------------------------------------------------------------------------
  const Native = window.WebSocket;
  window.WebSocket = class extends Native {
    constructor(...args) {
      super(...args);
      this.addEventListener("message", () => probe.arrived.push(performance.now()));   // before trame's
    }
    send(data) { probe.sent.push(performance.now()); return super.send(data); }
  };
  const epoch = (ms) => ms - performance.timeOrigin;        // the server's epoch ms → this clock

  // --- what the views show ----------------------------------------------------------------------
  const slot = (el, prefix) => (el && el.id && el.id.startsWith(prefix) ? el.id.slice(prefix.length) : "");
  const state = (key) => (window.trame && window.trame.state ? window.trame.state.get(key) : null);
  const wake = () => { for (const check of probe.waiting.slice()) check(); };

  function update(v) {                      // view v shows something new? log it, stamp its paint
    const canvas = document.getElementById("cv-" + v), s = views[v];
    if (!canvas) return;
    const now = canvas.hidden ? { source: "img", ...s.img }
      : { source: "canvas", ...s.drawn, width: canvas.width };
    if (now.madeAt < 0 || (s.last && s.last.source === now.source && s.last.madeAt === now.madeAt)) return;
    const event = { ...now, t: performance.now(), painted: null };
    s.last = event;
    probe.shown[v].push(event);
    requestAnimationFrame(() => requestAnimationFrame(() => { event.painted = performance.now(); wake(); }));
  }

  const context = CanvasRenderingContext2D.prototype;
  for (const name of ["putImageData", "drawImage"]) {
    const original = context[name];
    context[name] = function (...args) {
      const out = original.apply(this, args);
      const v = slot(this.canvas, "cv-");
      if (views[v]) {
        const tint = state("tint");
        views[v].drawn = { madeAt: performance.now(), seq: state("scene_seq"), served: tint && tint.served };
        queueMicrotask(() => update(v));    // after the page's task: it unhides the canvas after drawing
      }
      return out;
    };
  }

  function newSource(img, v) {
    const src = img.getAttribute("src"), madeAt = performance.now(), seq = state("shown_seq");
    const served = state("served");
    if (!src) return;
    img.decode().then(() => {
      if (img.getAttribute("src") !== src) return;        // replaced meanwhile: the newer one counts
      views[v].img = { madeAt, width: img.naturalWidth, seq, served };
      update(v);
    }, () => {});                                         // (rejected when replaced while decoding)
  }

  new MutationObserver((records) => {
    for (const r of records) {
      const img = slot(r.target, "img-"), canvas = slot(r.target, "cv-");
      if (views[img] && r.attributeName === "src") newSource(r.target, img);
      if (views[canvas] && r.attributeName === "hidden") update(canvas);
    }
  }).observe(document, { subtree: true, attributes: true, attributeFilter: ["src", "hidden"] });

  // --- measuring --------------------------------------------------------------------------------
  probe.arm = () => {                       // (the logs start again: a long run keeps no old ones)
    probe.since = performance.now();
    probe.input = [];
    probe.sent = [];
    probe.arrived = [];
    for (const v of VIEWS) probe.shown[v] = [];
  };
  probe.stamp = (type) => {                 // the first input of `type` since arm()
    const e = probe.input.find((x) => x.type === type && x.t >= probe.since);
    return e ? e.t : null;
  };

  // the time both views are painted with content made after `stamp` (and at least `width` wide)
  function bothPainted(after, width, seq) {
    const fresh = (x) => x.madeAt > after && (seq === null || x.seq >= seq);
    let last = 0, lastEvent = null;
    const sources = [], widths = [];
    for (const v of VIEWS) {
      const e = probe.shown[v].find((x) => fresh(x) && x.width >= width);
      if (!e || e.painted === null) return null;
      if (e.painted >= last) { last = e.painted; lastEvent = e; }
      sources.push(e.source);
      widths.push(e.width);
    }
    return { painted: last, sources, widths, event: lastEvent };
  }

  // the first paint's stages (ms each; null where a stamp is missing), from the view painted last
  function stages(stamp, e) {
    const send = probe.sent.find((t) => t >= stamp);
    const served = Array.isArray(e.served) ? e.served.map(epoch) : null;
    const arrival = served ? probe.arrived.find((t) => t >= served[1]) : undefined;
    const span = (a, b) => (a === undefined || b === undefined || a === null || b === null ? null : b - a);
    return { page_in: span(stamp, send), to_server: span(send, served && served[0]),
             server: served && served[1] - served[0], to_page: span(served && served[1], arrival),
             page_out: span(arrival, e.madeAt), paint: span(e.madeAt, e.painted) };
  }

  // → {stamp, first, full: ms after the stamp (null: not seen within `timeout` ms); sources, widths:
  //    what each view showed first ("canvas" or "img", pixels wide)}
  probe.measure = (type, full, timeout, seq, sinceArm) => new Promise((resolve) => {
    const began = performance.now();
    const check = () => {
      const stamp = probe.stamp(type), after = sinceArm ? probe.since : stamp;
      const first = stamp === null ? null : bothPainted(after, 0, seq);
      const whole = stamp === null ? null : bothPainted(after, full, seq);
      if (!whole && performance.now() - began < timeout) return;
      probe.waiting.splice(probe.waiting.indexOf(check), 1);
      clearInterval(timer);
      resolve({ stamp, first: first && first.painted - stamp, full: whole && whole.painted - stamp,
                sources: first ? first.sources : [], widths: first ? first.widths : [],
                stages: first && stamp !== null ? stages(stamp, first.event) : null });
    };
    probe.waiting.push(check);
    const timer = setInterval(check, 50);   // (for the timeout: painting wakes it otherwise)
    check();
  });

  // frames the first view showed with content made in [from, to] (a drag's frames)
  probe.frames = (from, to) => probe.shown.a.filter((e) => e.madeAt >= from && e.madeAt <= to).length;

  // a hash of the pixels each view shows (read after a measurement, outside the timed span)
  probe.look = () => VIEWS.map((v) => {
    const canvas = document.getElementById("cv-" + v), img = document.getElementById("img-" + v);
    let pixels;
    if (canvas && !canvas.hidden) {
      pixels = canvas.getContext("2d").getImageData(0, 0, canvas.width, canvas.height).data;
    } else if (img && img.naturalWidth) {
      const copy = new OffscreenCanvas(img.naturalWidth, img.naturalHeight).getContext("2d");
      copy.drawImage(img, 0, 0);
      pixels = copy.getImageData(0, 0, img.naturalWidth, img.naturalHeight).data;
    } else {
      return "nothing";
    }
    const words = new Uint32Array(pixels.buffer, pixels.byteOffset, pixels.byteLength >> 2);
    let h = 0x811c9dc5;                     // FNV-1a over the RGBA words
    for (let i = 0; i < words.length; i++) h = Math.imul(h ^ words[i], 16777619);
    return (h >>> 0).toString(16);
  });
})();
