"""Break the core on purpose and see which tests notice: ``python tests/mutations.py [--page] [--only TEXT]``.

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
        "tests/core/test_properties.py", "tests/core/test_core_twins.py")
PAGE = ("tests/web/page/test_web_screen.py", "tests/web/page/test_web_browser.py")
EVAL, SHADE, PLAN = "explorer/core/evaluate.py", "explorer/core/shading.py", "explorer/core/plan.py"
POINT, MODELS = "explorer/core/pointwise.py", "explorer/core/models.py"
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
    Mutation("n·l > 0 gate removed", POINT, "if not (n_dot_l > 0.0 and cos_beta > cutoff):",
             "if not (cos_beta > cutoff):"),
    Mutation("n·l > 0 gate changed to >= 0", POINT, "if not (n_dot_l > 0.0 and cos_beta > cutoff):",
             "if not (n_dot_l >= 0.0 and cos_beta > cutoff):"),
    Mutation("clamp of cos β to <= 1 dropped", POINT, "return min(cos_beta, 1.0) ** shininess",
             "return cos_beta ** shininess"),
    Mutation("l + v threshold set to 0", SHADE, "MIN_HALFWAY_LENGTH2 = 1.0e-12", "MIN_HALFWAY_LENGTH2 = 0.0"),
    Mutation("eye-at-point guard removed", POINT, "if not (defined and v_len[i] > 0.0):", "if not defined:"),
    Mutation("Lambert max(0, n·l) dropped", POINT, "return max(n_dot_l, 0.0)", "return n_dot_l"),
    Mutation("attenuation floor removed", POINT,
             "return 1.0 / max((d * c3 + c2) * d + c1, MIN_ATTENUATION_DENOMINATOR)",
             "return 1.0 / ((d * c3 + c2) * d + c1)"),
    Mutation("attenuation c3·d instead of c3·d²", POINT, "max((d * c3 + c2) * d + c1,",
             "max((c3 + c2) * d + c1,"),
    Mutation("r = 2n(n·l) + l", SHADE, "return 2.0 * n * n_dot_l - l", "return 2.0 * n * n_dot_l + l"),
    Mutation("Schlick's (1 − cos α)^4", POINT, "(t2 * t2 * t)", "(t2 * t2)"),
    Mutation("h = 0 lobe cut at 0 removed", POINT, "if shininess > 0.0 else 0.0",
             "if shininess > 0.0 else -1.0"),
    Mutation("k_s = 0 still plans E_s", PLAN, "material.fresnel or (material.ks > 0 and",
             "material.fresnel or (material.ks >= 0 and"),
    Mutation("h⃗ constant with a local viewer", PLAN, 'directional and viewer == "infinite"', "directional"),
    Mutation("a dark light is not skipped", PLAN,
             "elif light.intensity == 0 or not any(c > 0 for c in light.color):", "elif False:"),
    Mutation("subnormal distance not rescaled", POINT, "if d < NORMAL_MIN:", "if False:"),
    Mutation("E_a with k_d instead of k_a", SHADE, "* material.ka", "* material.kd"),
    Mutation("specular weight k_s dropped", EVAL,
             "np.asarray(mat.specular_color) * (1.0 if mat.fresnel else mat.ks)",
             "np.asarray(mat.specular_color) * 1.0"),
    # the twins the core no longer keeps by hand: the weight key, the tables' columns, the registry
    Mutation("weight key without the light table", EVAL, "*map(_bits, loop_inputs(q))",
             "*map(_bits, loop_inputs(q)._replace(lights=None))"),
    Mutation("weight key without the model's cosine", EVAL, "if isinstance(x, np.ndarray) else x",
             "if isinstance(x, np.ndarray) else (x if isinstance(x, bool) else None)"),
    Mutation("k_s in the spec without Fresnel (re-shades on a colour change)", EVAL,
             '"KS": mat.ks if mat.fresnel else 0.0', '"KS": mat.ks'),
    Mutation("a light column's offset off by one", POINT, 'HALFWAY, LIGHT_COLUMNS = _LIGHT["HALFWAY"],',
             'HALFWAY, LIGHT_COLUMNS = _LIGHT["HALFWAY"] - 1,'),
    Mutation("the registry's names a snapshot", MODELS, "MODELS: Sequence[str] = RegisteredNames()",
             'MODELS: Sequence[str] = ("phong", "blinn-phong", "phong-fresnel")'),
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


def stale(root: Path, mutations: tuple[Mutation, ...]) -> list[str]:
    """The mutations whose text no longer occurs ``count`` times in ``root``'s files (the code
    moved on): each would stop the run, so they are all named before it starts."""
    return [f"{m.name}: {m.old!r} occurs {(root / m.path).read_text().count(m.old)} times in {m.path}, "
            f"expected {m.count}" for m in mutations if (root / m.path).read_text().count(m.old) != m.count]


def apply(copy: Path, m: Mutation) -> str:
    path = copy / m.path
    text = path.read_text()
    if stale(copy, (m,)):
        raise SystemExit(stale(copy, (m,))[0])
    path.write_text(text.replace(m.old, m.new))
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--page", action="store_true", help="also hide the views and run the browser tests")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per test run (default 900)")
    parser.add_argument("--only", default="", help="run only the mutations whose name contains this text")
    args = parser.parse_args(argv)
    outdated = stale(ROOT, CORE + HIDDEN)
    if outdated:
        print("mutations that no longer apply:\n  " + "\n  ".join(outdated), file=sys.stderr)
        return 1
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
        plan = [(m, files, extra) for m, files, extra in plan if args.only in m.name]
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
