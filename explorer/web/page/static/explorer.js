// Lighting Explorer: what the page does by itself (served with the package; nothing is fetched).
//
// - marks the page with its role (teacher; student in sessions mode; follower), which the server knows
//   from the teacher's cookie; only styling depends on it: what a follower may do is decided on the server;
// - lets the page be zoomed (trame's index.html forbids it: maximum-scale=1);
// - sizes the views to the first screen (--view-side) and, on the teacher's page only, tells the
//   server the size in device pixels (view_fit), debounced, so the frames are rendered at the
//   size they are shown: a view is never shown larger than its frame (--view-max, see viewMax);
// - gives each slider's thumb (which Vuetify renders) its description and the value it sets
//   (aria-describedby, aria-valuetext "h = 50"); PageUp / PageDown move a slider ten steps;
// - Enter or Space on a focused view probes a pixel (the middle, or the last probed one), Shift +
//   arrows move the probe one pixel of the frame, Shift + Alt (or Ctrl) + arrows ten; the probe
//   itself is the server's (the 'probe' trigger), the page only picks the pixel;
// - the "skip to the views" link focuses the first view;
// - a lesson's new step scrolls the lesson column to the step's text;
// - a student's page (sessions mode) says "still here" while it is visible, so that reading keeps
//   the seat: the idle timeout ends only explorers whose page is closed or hidden.
(function () {
  "use strict";
  const FIT_DELAY = 150;       // ms of quiet before the new size is sent (a window drag sends once)
  const MIN_SIDE = 64;         // CSS px: the smallest view the layout makes

  // --- role -------------------------------------------------------------------------------------
  let role = null;
  // a student (sessions mode) drives their own explorer, as the teacher drives theirs
  const controls = () => role === "teacher" || role === "student";
  fetch("explorer-role", { credentials: "same-origin", cache: "no-store" })
    .then((r) => (r.ok ? r.json() : { role: "follower" }))
    .then((j) => j.role === "teacher" || j.role === "student" ? j.role : "follower")
    .catch(() => "follower")
    .then((r) => { role = r; document.documentElement.dataset.role = r; narrowStart(); schedule(); });

  // --- zoom -------------------------------------------------------------------------------------
  const viewport = document.querySelector("meta[name=viewport]");
  if (viewport) viewport.setAttribute("content", "width=device-width, initial-scale=1");

  const trame = () => window.trame && window.trame.state ? window.trame : null;

  // --- the views' size --------------------------------------------------------------------------
  let sent = "", timer = 0;

  function layout() {
    const row = document.getElementById("views");
    const t = trame();
    if (!row || !t) return;
    const views = Array.from(row.children).filter((v) => v.classList.contains("view"));
    const n = Math.max(1, views.length);
    const gap = parseFloat(getComputedStyle(row).columnGap) || 0;
    const perWidth = Math.floor((row.clientWidth - gap * (n - 1)) / n);
    const box = (views[0] && views[0].querySelector(".view-box")) || row;
    const projector = !!document.querySelector(".explorer-projector");
    const below = projector ? 64 : 52;          // the timing line stays on the first screen
    const top = box.getBoundingClientRect().top + window.scrollY;
    const perHeight = Math.floor(window.innerHeight - top - below);
    const side = Math.max(MIN_SIDE, Math.min(perWidth, perHeight));
    row.style.setProperty("--view-side", side + "px");
    viewMax();
    if (!controls()) return;
    const dpr = window.devicePixelRatio || 1;
    const fit = [Math.round(side * dpr), Math.round(side * dpr)];
    asked = fit[0];
    viewMax();
    const key = fit.join("x");
    if (key !== sent) {
      sent = key;
      t.state.set("view_fit", fit);
    }
    document.documentElement.dataset.viewFit = key;   // what this page asked for (tests wait for it)
  }

  // never more than one CSS pixel per image pixel; on the teacher's page, when the frame has the
  // device pixels it asked for, one device pixel per image pixel (crisp on a HiDPI screen too).
  // A frame capped below that (the core's 2048, the menu) and a follower's page (the teacher's
  // frame) are shown at up to one CSS pixel per image pixel rather than at a fraction of the view.
  let asked = 0;
  function viewMax() {
    const row = document.getElementById("views"), t = trame();
    if (!row || !t) return;
    const full = Number(t.state.get("view_full")) || 1024;
    const crisp = controls() && full >= asked;
    row.style.setProperty("--view-max", (crisp ? full / (window.devicePixelRatio || 1) : full) + "px");
  }

  function schedule() {
    clearTimeout(timer);
    document.documentElement.dataset.layoutPending = "1";   // tests and scripts wait for the layout
    timer = setTimeout(() => { layout(); delete document.documentElement.dataset.layoutPending; }, FIT_DELAY);
  }

  // a page opened on a narrow window (a phone, a laptop zoomed to 200 %) starts with the controls
  // closed: there they would lie over the views (layout.py: DRAWER_BESIDE)
  const DRAWER_BESIDE = 1200;
  let narrowDone = false;
  function narrowStart() {
    const t = trame();
    if (narrowDone || !t || role === null) return;
    narrowDone = true;
    if (controls() && window.innerWidth < DRAWER_BESIDE && t.state.get("drawer")) t.state.set("drawer", false);
  }

  let watching = false;
  function watch() {
    const t = trame(), main = document.getElementById("main"), drawer = document.getElementById("drawer");
    if (!t || !main || !drawer) return false;
    if (!watching) {
      watching = true;
      narrowStart();
      watchSliders(drawer);
      new ResizeObserver(schedule).observe(main);
      // a view appears or goes (the |Δ| view once its image exists, the second view's menu)
      const row = document.getElementById("views");
      if (row) new MutationObserver(schedule).observe(row, { childList: true });
      window.addEventListener("resize", schedule);
      t.state.watch(["view_full"], viewMax);
      t.state.watch(["projector", "drawer", "model_b", "show_diff", "error"], () => setTimeout(schedule, 0));
    }
    schedule();
    return true;
  }
  const waiting = setInterval(() => { if (watch()) clearInterval(waiting); }, 100);

  // --- sliders: description, the value they set, ten steps a page -------------------------------
  function describeSliders(root) {
    root.querySelectorAll(".control[data-desc]").forEach((control) => {
      const thumb = control.querySelector("[role=slider]");
      if (!thumb) return;
      if (thumb.getAttribute("aria-describedby") !== control.dataset.desc) {
        thumb.setAttribute("aria-describedby", control.dataset.desc);
      }
      const text = control.dataset.valuetext;
      if (text && thumb.getAttribute("aria-valuetext") !== text) thumb.setAttribute("aria-valuetext", text);
    });
  }
  // only the drawer holds sliders: the views' frequent changes are not watched
  function watchSliders(drawer) {
    describeSliders(drawer);
    new MutationObserver(() => describeSliders(drawer)).observe(drawer, {
      subtree: true, childList: true, attributes: true, attributeFilter: ["data-valuetext", "aria-valuenow"],
    });
  }

  document.addEventListener("keydown", (event) => {
    const thumb = event.target;
    if (!(thumb instanceof Element) || thumb.getAttribute("role") !== "slider" || event.isTrusted === false) return;
    if (event.key !== "PageUp" && event.key !== "PageDown") return;
    event.preventDefault();
    event.stopImmediatePropagation();
    const key = event.key === "PageUp" ? "ArrowRight" : "ArrowLeft";
    (async () => {            // one step at a time: Vuetify steps from the value it was last given
      for (let i = 0; i < 10; i++) {
        thumb.dispatchEvent(new KeyboardEvent("keydown", { key, code: key, bubbles: true, cancelable: true }));
        await new Promise((resolve) => setTimeout(resolve, 0));
      }
    })();
  }, true);

  // --- the probe from the keyboard --------------------------------------------------------------
  const PROBE_MOVES = { ArrowLeft: [0, -1], ArrowRight: [0, 1], ArrowUp: [-1, 0], ArrowDown: [1, 0] };
  const PROBE_BIG_STEP = 10;   // frame pixels a step with Alt or Ctrl held too
  document.addEventListener("keydown", (event) => {
    const img = event.target, t = trame();
    if (!t || !(img instanceof HTMLImageElement) || !img.classList.contains("view-img")) return;
    const view = img.id.replace("img-", "");
    if (view !== "a" && view !== "b") return;
    const move = event.shiftKey ? PROBE_MOVES[event.key] : null;   // Shift + arrows: the probe
    if (!move && event.key !== "Enter" && event.key !== " ") return;
    event.preventDefault();
    event.stopImmediatePropagation();
    const h = img.naturalHeight, w = img.naturalWidth;
    if (!h || !w) return;
    const probe = t.state.get("probe");
    let row = Math.floor(h / 2), col = Math.floor(w / 2);
    if (probe && probe.view === view && probe.row < h && probe.col < w) { row = probe.row; col = probe.col; }
    if (move) {
      const step = event.altKey || event.ctrlKey || event.metaKey ? PROBE_BIG_STEP : 1;
      row = Math.min(h - 1, Math.max(0, row + move[0] * step));
      col = Math.min(w - 1, Math.max(0, col + move[1] * step));
    }
    t.trigger("probe", [view, row, col]);
  }, true);

  // --- skip to the views -----------------------------------------------------------------------
  window.explorerSkipToViews = (event) => {
    const view = document.querySelector("#views .view-img");
    if (!view) return;
    if (event) event.preventDefault();
    view.focus();
  };

  // --- a new lesson step: its text at the top of the lesson's column ---------------------------
  let lessonAt = "";
  function lessonStep() {
    const t = trame(), lesson = t && t.state.get("lesson");
    const at = lesson && lesson.lesson_id ? lesson.lesson_id + "/" + lesson.step_index : "";
    if (at === lessonAt) return;
    const opened = !lessonAt.startsWith((lesson && lesson.lesson_id) + "/");
    lessonAt = at;
    setTimeout(() => {          // after Vue has put the step's text in
      const read = document.getElementById("lesson-read"), step = document.getElementById("lesson-step");
      if (read && step) read.scrollTop = opened && lesson.step_index === 0 ? 0 : step.offsetTop;
    }, 50);
  }
  const lessonWatch = setInterval(() => {
    const t = trame();
    if (!t) return;
    clearInterval(lessonWatch);
    t.state.watch(["lesson"], lessonStep);
  }, 100);

  // --- still here (sessions mode) ---------------------------------------------------------------
  // every heartbeat_ms (the student's explorer sets it well inside its idle timeout) while the page
  // is visible; a hidden tab sends nothing, so its seat goes back after the timeout
  let beat = 0;
  setInterval(() => {
    const t = trame(), every = t && t.state.get("heartbeat_ms");
    if (role !== "student" || !every || document.visibilityState !== "visible") return;
    if (Date.now() - beat >= every) { beat = Date.now(); t.trigger("still_here"); }
  }, 1000);

  // --- copy the share link ----------------------------------------------------------------------
  // The Clipboard API exists only in a secure context (https, or http on localhost); a class that
  // reaches the server as http://HOST:PORT gets the old select-and-copy on the link field.  The
  // button shows "copied" for a moment, and a screen reader hears it.
  window.explorerCopyLink = () => {
    const link = document.getElementById("share-link"), button = document.getElementById("copy-link");
    const field = link && (link.tagName === "INPUT" ? link : link.querySelector("input"));
    if (!field || !field.value) return;
    const copied = () => {
      if (!button) return;
      button.dataset.copied = "copied";
      button.setAttribute("aria-label", "link copied");
      setTimeout(() => { delete button.dataset.copied; button.setAttribute("aria-label", "copy the link"); }, 1500);
    };
    const selectAndCopy = () => {
      field.select();
      try { if (document.execCommand("copy")) copied(); } catch (error) { /* nothing to copy with */ }
    };
    if (window.isSecureContext && navigator.clipboard) {
      navigator.clipboard.writeText(field.value).then(copied, selectAndCopy);
    } else {
      selectAndCopy();
    }
  };

  // --- the formula card: its width and the pixel ratio (card_fit), on the teacher's page -------------
  // The server draws the formula for them (explorer/web/session/cards.py), one device pixel per image
  // pixel at a text size the back row reads; a zoom or a window drag changes the card's width.
  let cardSent = "", cardTimer = 0;
  function cardFit() {
    const box = document.getElementById("formula-box"), t = trame();
    if (!box || !t || !controls()) return;
    const style = getComputedStyle(box);
    const width = box.clientWidth - parseFloat(style.paddingLeft) - parseFloat(style.paddingRight);
    const fit = [Math.max(0, Math.floor(width)), window.devicePixelRatio || 1];
    const key = fit.join("x");
    if (key !== cardSent) { cardSent = key; t.state.set("card_fit", fit); }
    document.documentElement.dataset.cardFit = key;   // what this page asked for (tests wait for it)
  }
  const cardWaiting = setInterval(() => {
    const box = document.getElementById("formula-box");
    if (!box || !trame() || role === null) return;
    clearInterval(cardWaiting);
    new ResizeObserver(() => { clearTimeout(cardTimer); cardTimer = setTimeout(cardFit, FIT_DELAY); }).observe(box);
    cardFit();
  }, 100);
})();
