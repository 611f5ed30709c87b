// Lighting Explorer: a share link (?scene=…) opened by a page that follows the teacher.
//
// A follower's views show the teacher's scene (that is what following means), so the link cannot
// take them over; instead of ignoring it silently, the page asks the server once for a preview —
// the link's scene drawn small ('preview_link', explorer/web/session/preview.py), answered to this
// page alone — and shows it in a dialog with the reason, or says plainly why there is none.
(function () {
  "use strict";
  if (!/[?&]scene=/.test(window.location.search)) return;

  function element(tag, attrs, ...children) {
    const e = document.createElement(tag);
    Object.entries(attrs || {}).forEach(([k, v]) => e.setAttribute(k, v));
    children.forEach((c) => e.append(c));
    return e;
  }

  // the server's reason as a sentence: capital first letter, full stop
  const sentence = (text) => text.charAt(0).toUpperCase() + text.slice(1) + (/[.!?]$/.test(text) ? "" : ".");

  function show(answer) {
    const ok = answer && Array.isArray(answer.views) && answer.views.length;
    const dialog = element("dialog", { id: "link-preview", class: "explorer-preview",
                                       "aria-labelledby": "link-preview-title" });
    dialog.append(element("h2", { id: "link-preview-title" },
                          ok ? "This link's scene (a preview)" : "This link's scene is not shown"));
    dialog.append(element("p", { class: "preview-note" }, ok ? answer.note
      : "Your page follows the teacher's explorer (view only), so its views show the teacher's " +
        "scene, not this link's. " + sentence((answer && answer.error) || "the preview could not be drawn")));
    if (ok) {
      const views = element("div", { class: "preview-views" });
      answer.views.forEach((v) => {
        views.append(element("figure", {},
          element("img", { src: v.src, alt: v.title + " view of the link's scene" }),
          element("figcaption", {}, v.title)));
      });
      dialog.append(views);
    }
    dialog.append(element("p", { class: "preview-how" },
      "To change this scene yourself, open the link in your own explorer (run ", element("code", {}, "explorer serve"),
      " and add this address's ", element("code", {}, "?scene=…"), " part to its address), or ask the teacher to show it."));
    const close = element("button", { type: "button", id: "link-preview-close", autofocus: "" }, "Close");
    close.addEventListener("click", () => dialog.close());
    dialog.append(element("div", { class: "preview-actions" }, close));
    dialog.addEventListener("close", () => dialog.remove());
    document.body.append(dialog);
    dialog.showModal();
  }

  // once this page knows its role and trame's client is connected (it has the server's state)
  const waiting = setInterval(() => {
    const role = document.documentElement.dataset.role, t = window.trame;
    if (!role || !t || !t.state || t.state.get("frame_count") === undefined) return;
    clearInterval(waiting);
    if (role !== "follower") return;      // a teacher's or a student's page opens the link itself
    Promise.resolve(t.trigger("preview_link", [window.location.search]))
      .then(show, () => show({ error: "The server did not answer." }));
  }, 200);
})();
