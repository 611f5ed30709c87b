// Lighting Explorer: mark the page with its role (teacher or follower), which the server knows from
// the teacher's cookie. Only styling depends on it: what a follower may do is decided on the server.
(function () {
  fetch("explorer-role", { credentials: "same-origin", cache: "no-store" })
    .then((r) => (r.ok ? r.json() : { role: "follower" }))
    .then((j) => { document.documentElement.dataset.role = j.role === "teacher" ? "teacher" : "follower"; })
    .catch(() => { document.documentElement.dataset.role = "follower"; });
})();
