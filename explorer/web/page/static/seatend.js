// Lighting Explorer: when a student's explorer ends (sessions mode), the page says why and starts again.
//
// - keeps the last scene the views showed, as a share-link parameter, in this tab's sessionStorage:
//   it asks the server for it (the 'shown_link' trigger) once the views have settled, never per step
//   of a slider (the link is the whole scene compressed: the server builds it only when asked);
// - the explorer says why it ends before it stops (the page key seat_end, explorer/web/server/student.py:
//   the idle timeout, the class's server gone or stopping), with the student's scene;
// - when the connection closes, a card over the page (in place of trame's "Connection closed") says
//   why — or, when nothing said so (the process killed, the network lost), that the connection to the
//   explorer was lost — and offers "Start again with my last scene" (the class's address with
//   ?scene=<that link>: a new seat, whose page opens the link) and a plain "Start again".
(function () {
  "use strict";
  const SETTLED_MS = 1000;      // the views showed the same frames this long: the scene is worth keeping
  const KEPT = "explorer-last-scene";
  const trame = () => window.trame && window.trame.state ? window.trame : null;
  const student = () => document.documentElement.dataset.role === "student";
  let ended = null;             // why the explorer ends, once it said so (seat_end)
  let leaving = false;          // the page is being left (a reload, a link): its connection closes too

  // --- the last scene the views showed ----------------------------------------------------------
  function keep(link) {
    if (typeof link !== "string" || !link) return;
    try { sessionStorage.setItem(KEPT, link); } catch (error) { /* storage off: the seat_end link only */ }
  }
  function kept() {
    try { return sessionStorage.getItem(KEPT) || ""; } catch (error) { return ""; }
  }
  let settleTimer = 0;
  function settled() {
    clearTimeout(settleTimer);
    settleTimer = setTimeout(() => {
      const t = trame();
      if (!document.documentElement.dataset.role) { settled(); return; }    // the role comes soon
      if (!t || !student() || ended) return;
      t.trigger("shown_link").then((shown) => {
        // the frames the page has now (an older answer than the page's frames is not kept)
        if (shown && shown.seq === t.state.get("shown_seq")) keep(shown.link);
      }, () => {});
    }, SETTLED_MS);
  }

  // --- the card ---------------------------------------------------------------------------------
  const REASONS = {
    lost: { title: "The connection to your explorer was lost",
            reason: "Nothing said why: its process may have stopped, or the network is down." },
  };

  function element(tag, attrs, text) {
    const e = document.createElement(tag);
    Object.entries(attrs).forEach(([k, v]) => e.setAttribute(k, v));
    if (text) e.textContent = text;
    return e;
  }

  function restartUrl(link) {
    const base = window.location.pathname;
    return link ? base + "?scene=" + encodeURIComponent(link) : base;
  }

  function show(end) {
    if (leaving) return;
    ended = end;
    const link = end.link || kept();
    keep(end.link);
    const old = document.getElementById("seat-end");
    if (old) old.remove();
    const t = trame();
    const card = element("div", { id: "seat-end", class: "seat-end", role: "alertdialog", "aria-modal": "true",
                                  "aria-labelledby": "seat-end-title", "aria-describedby": "seat-end-reason" });
    if (t && t.state.get("projector")) card.classList.add("seat-end-projector");
    const box = element("div", { class: "seat-end-card" });
    box.append(element("h2", { id: "seat-end-title" }, end.title || "Your explorer has closed"),
               element("p", { id: "seat-end-reason" }, end.reason),
               element("p", { class: "seat-end-hint" }, link
                 ? "Starting again gives you a new explorer; your last scene comes with you."
                 : "Starting again gives you a new explorer, with the scene the teacher sent."));
    const actions = element("div", { class: "seat-end-actions" });
    const restore = element("a", { id: "seat-end-restore", class: "seat-end-button seat-end-primary",
                                   href: restartUrl(link) }, "Start again with my last scene");
    restore.hidden = !link;
    const fresh = element("a", { id: "seat-end-fresh", class: "seat-end-button", href: restartUrl("") },
                          "Start again");
    actions.append(restore, fresh);
    box.append(actions);
    card.append(box);
    document.body.append(card);
    const app = document.getElementById("app");
    if (app) app.inert = true;             // the keyboard stays on the card
    (link ? restore : fresh).focus();
  }

  function closed() {
    if (!student() || leaving) return;
    if (ended) { if (!document.getElementById("seat-end")) show(ended); return; }
    show({ ...REASONS.lost, link: "" });
  }

  window.addEventListener("pagehide", () => { leaving = true; });

  const waiting = setInterval(() => {
    const t = trame();
    if (!t || !t.client || typeof t.addConnectListener !== "function") return;
    clearInterval(waiting);
    t.state.watch(["shown_seq"], settled);
    t.state.watch(["seat_end"], (end) => { if (end && student()) show(end); });
    t.addConnectListener(() => {
      t.client.onConnectionClose(closed);
      t.client.onConnectionError(closed);
    });
  }, 100);
})();
