"""The README opens with the run and test commands, and `.ci/run` runs exactly the test command."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _readme_commands() -> dict[str, str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"\*\*(Run|Test)\*\*[^\n]*\n\n```sh\n(.+?)\n```", text)
    return {label.lower(): cmd for label, cmd in blocks}


def test_readme_opens_with_run_and_test_commands():
    cmds = _readme_commands()
    assert set(cmds) == {"run", "test"}
    assert "pytest" in cmds["test"] and "pip install" in cmds["test"]
    assert "explorer" in cmds["run"] and "pip install" in cmds["run"]


def test_ci_runs_exactly_the_readme_test_command():
    ci_lines = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert _readme_commands()["test"] in ci_lines
