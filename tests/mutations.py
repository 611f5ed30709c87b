"""Break the core on purpose and see which tests notice: ``python tests/mutations.py [--page]``.

Each mutation is one plausible mistake in the lecture's formulas or their guards (a sign, a
clamp, a threshold, a skipped term) applied to a scratch copy of the project; the fast test
files (:data:`FAST`) then run on that copy.  A mutation the tests do not fail *survives*: it
needs a test, or a note saying why it changes nothing.  ``--page`` also hides the views with
CSS (opacity 0, display none, zero size), the probe and accuracy tables, the insight plots and
the accuracy card, and runs the browser tests (after checking they pass unmutated), which must fail.

Prints one line per mutation and a summary table (Markdown) to paste into an issue note.  Never
touches the working tree: the copy lives in a temporary folder.  Hypothesis runs with the
``mutation`` profile (no shrinking: a failing example is enough here, and shrinking one can take
minutes).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FAST = ("tests/core/test_hard_cases.py", "tests/core/test_shading.py", "tests/core/test_plan.py",
        "tests/core/test_properties.py")
PAGE = ("tests/web/page/test_web_screen.py", "tests/web/page/test_web_browser.py")
EVAL, SHADE, PLAN = "explorer/core/evaluate.py", "explorer/core/shading.py", "explorer/core/plan.py"
CSS = "explorer/web/page/static/explorer.css"


@dataclass(frozen=True)
class Mutation:
    """Replace ``old`` by ``new`` in ``path`` (it must occur exactly ``count`` times)."""

    name: str
    path: str
    old: str
    new: str
    count: int = 1


CORE = (
    Mutation("n·l > 0 gate removed", EVAL, "inside = n_dot_l > 0 ", "inside = n_dot_l == n_dot_l ", 2),
    Mutation("n·l > 0 gate changed to >= 0", EVAL, "inside = n_dot_l > 0 ", "inside = n_dot_l >= 0 ", 2),
    Mutation("clamp of cos β to <= 1 dropped", SHADE, "np.clip(c, cutoff, 1.0, out=c)",
             "np.maximum(c, cutoff, out=c)"),
    Mutation("l + v threshold set to 0", SHADE, "MIN_HALFWAY_LENGTH2 = 1.0e-12", "MIN_HALFWAY_LENGTH2 = 0.0"),
    Mutation("eye-at-point guard removed", EVAL, "inside &= view.defined ", "inside &= True "),
    Mutation("Lambert max(0, n·l) dropped", EVAL, "np.maximum(n_dot_l, 0.0, out=w)", "w[...] = n_dot_l"),
    Mutation("attenuation floor removed", SHADE, "np.maximum(den, MIN_ATTENUATION_DENOMINATOR, out=den)",
             "den += 0.0"),
    Mutation("attenuation c3·d instead of c3·d²", SHADE, "den *= d" + " " * 42 + "#",
             "den *= 1.0" + " " * 40 + "#"),
    Mutation("r = 2n(n·l) + l", SHADE, "return 2.0 * n * n_dot_l - l", "return 2.0 * n * n_dot_l + l"),
    Mutation("Schlick's (1 − cos α)^4", SHADE, "(t2 * t2 * t)", "(t2 * t2)"),
    Mutation("h = 0 lobe cut at 0 removed", SHADE, "inside &= c > cutoff", "inside &= c >= -1.0"),
    Mutation("k_s = 0 still plans E_s", PLAN, "specular_on = (material.ks > 0 or material.fresnel)",
             "specular_on = (material.ks >= 0 or material.fresnel)"),
    Mutation("h⃗ constant with a local viewer", PLAN, 'directional and viewer == "infinite"', "directional"),
    Mutation("a dark light is not skipped", PLAN,
             "elif light.intensity == 0 or not any(c > 0 for c in light.color):", "elif False:"),
    Mutation("subnormal distance not rescaled", EVAL, "if subnormal.any():", "if False:"),
    Mutation("E_a with k_d instead of k_a", SHADE, "* material.ka", "* material.kd"),
    Mutation("specular weight k_s dropped", EVAL,
             "np.asarray(mat.specular_color) * (1.0 if mat.fresnel else mat.ks)",
             "np.asarray(mat.specular_color) * 1.0"),
)
HIDDEN = (
    Mutation("views hidden: opacity 0", CSS, "/* roles", ".view-img { opacity: 0 !important; }\n/* roles"),
    Mutation("views hidden: display none", CSS, "/* roles",
             ".view-img { display: none !important; }\n/* roles"),
    Mutation("views hidden: 0 px", CSS, "/* roles",
             ".view-img { width: 0 !important; height: 0 !important; }\n/* roles"),
    Mutation("tables hidden: the probe's and the accuracy card's (opacity 0)", CSS, "/* roles",
             ".probe-table { opacity: 0 !important; }\n/* roles"),
    Mutation("plots hidden: lobe, formula, attenuation (opacity 0)", CSS, "/* roles",
             ".insight-img { opacity: 0 !important; }\n/* roles"),
    Mutation("accuracy card hidden (opacity 0)", CSS, "/* roles",
             "#panel-accuracy { opacity: 0 !important; }\n/* roles"),
)


def scratch_copy() -> Path:
    """The project's files (not its caches or venv) in a new temporary folder."""
    target = Path(tempfile.mkdtemp(prefix="explorer-mutations-"))
    ignore = shutil.ignore_patterns("__pycache__", ".hypothesis", ".pytest_cache", "*.nbi", "*.nbc")
    for name in ("explorer", "tests", "lessons"):
        shutil.copytree(ROOT / name, target / name, ignore=ignore, symlinks=True)
    for name in ("pyproject.toml", "README.md", "ARCHITECTURE.md"):
        shutil.copy2(ROOT / name, target / name)
    return target


def run(copy: Path, files: tuple[str, ...], timeout: float, extra: tuple[str, ...] = ("-x",)
        ) -> tuple[bool, str]:
    """(passed, the test run's last line) for ``files`` on ``copy``; ``extra`` pytest options."""
    env = {**os.environ, "PYTHONPATH": str(copy)}
    cmd = [sys.executable, "-m", "pytest", *files, *extra, "-q", "-p", "no:cacheprovider",
           "--hypothesis-profile=mutation", "--tb=no"]
    try:
        done = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return False, f"timed out after {timeout:.0f} s"
    lines = [line for line in done.stdout.strip().splitlines() if line.strip()]
    failed = re.findall(r"FAILED (\S+)", done.stdout)
    last = lines[-1] if lines else done.stderr.strip()[-200:]
    if "-x" not in extra:
        return done.returncode == 0, last + "".join(f"\n  failed: {name}" for name in failed)
    return done.returncode == 0, last + (f" — first: {failed[0]}" if failed else "")


def apply(copy: Path, m: Mutation) -> str:
    path = copy / m.path
    text = path.read_text()
    found = text.count(m.old)
    if found != m.count:
        raise SystemExit(f"{m.name}: {m.old!r} occurs {found} times in {m.path}, expected {m.count}")
    path.write_text(text.replace(m.old, m.new))
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--page", action="store_true", help="also hide the views and run the browser tests")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per test run (default 900)")
    args = parser.parse_args(argv)
    copy = scratch_copy()
    rows = []
    try:
        baseline = run(copy, FAST, args.timeout)
        print(f"baseline (no mutation): {baseline[1]}", flush=True)
        if not baseline[0]:
            print("the tests fail without any mutation: nothing to learn", file=sys.stderr)
            return 1
        page_extra: tuple[str, ...] = ("-x",)
        if args.page:                   # a test failing anyway would "catch" every CSS mutation:
            ok, text = run(copy, PAGE, args.timeout, extra=())    # those are left out, and named
            print(f"page baseline (no mutation): {text}", flush=True)
            broken = re.findall(r"failed: (\S+)", text)
            if not ok and not broken:
                print("the browser tests do not run without any mutation", file=sys.stderr)
                return 1
            page_extra += tuple(f"--deselect={name}" for name in broken)
        plan = [(m, FAST, ("-x",)) for m in CORE] + [(m, PAGE, page_extra) for m in HIDDEN if args.page]
        for m, files, extra in plan:
            original = apply(copy, m)
            start = time.monotonic()
            try:
                passed, last = run(copy, files, args.timeout, extra)
            finally:
                (copy / m.path).write_text(original)
            verdict = "SURVIVED" if passed else "caught"
            rows.append((m.name, verdict, last, time.monotonic() - start))
            print(f"{verdict:8s} {m.name}: {last} ({rows[-1][3]:.0f} s)", flush=True)
    finally:
        shutil.rmtree(copy, ignore_errors=True)
    print("\n| mutation | result | test run |\n|---|---|---|")
    for name, verdict, last, _ in rows:
        print(f"| {name} | {verdict} | {last} |")
    return 1 if any(v == "SURVIVED" for _, v, _, _ in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
