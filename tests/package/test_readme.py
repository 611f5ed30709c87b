"""The README opens with the run and test commands, and `.ci/run` runs exactly the test command."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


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


def test_ci_installs_nothing_but_what_the_readme_test_command_installs():
    """.ci/run is the README's test command and nothing else (so a fresh CI machine proves it)."""
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    commands = [line.strip() for line in ci if line.strip() and not line.lstrip().startswith("#")]
    assert commands == ["set -euo pipefail", 'cd "$(dirname "$0")/.."', _readme_commands()["test"]]


def test_both_commands_start_with_the_system_packages():
    cmds = _readme_commands()
    assert cmds["run"].startswith("sh tools/setup-system && ")
    assert cmds["test"].startswith("sh tools/setup-system --test && ")


# --- tools/setup-system, run against stand-ins for dpkg-query, apt-get, sudo, id, uname, python3, npm -

GL = ["libegl1", "libgl1", "libgl1-mesa-dri", "libglx-mesa0", "fonts-dejavu-core"]
FAKES = {
    "dpkg-query": 'for p in $FAKE_INSTALLED; do [ "$p" = "$3" ] && { printf "install ok installed"; '
                  "exit 0; }; done; exit 1",
    # installing npm puts a stand-in npm on PATH, as apt-get would put the real one
    "apt-get": 'echo "apt-get $*" >> "$FAKE_LOG"; case " $* " in *" npm "*) '
               'printf \'#!/bin/sh\\necho "npm $*" >> "$FAKE_LOG"\\n\' > "$FAKE_BIN/npm"; '
               'chmod +x "$FAKE_BIN/npm" ;; esac',
    "sudo": 'echo "sudo" >> "$FAKE_LOG"; "$@"',
    "id": 'echo "$FAKE_UID"',
    "uname": "echo Linux",
    "python3": 'exit "$FAKE_VENV"',
}


NPM_INSTALL = ("npm install --prefix {home}/.cache/lighting-explorer/node --no-audit --no-fund "
               "--loglevel=error configurable-http-proxy@5")


def _setup_system(tmp_path, *args: str, installed=(), uid=1000, venv_works=True, chromium=False,
                  npm=False, chp=False):
    """Run tools/setup-system with only the stand-ins on PATH (``npm``: a stand-in npm is there;
    ``chp``: configurable-http-proxy is installed in the cache folder); its exit code, output and
    the log of what it asked sudo, apt-get and npm to do."""
    import os
    import shutil
    import subprocess

    bin_ = tmp_path / "bin"
    bin_.mkdir()
    extra = {"chromium": "exit 0"} if chromium else {}
    if npm:
        extra["npm"] = 'echo "npm $*" >> "$FAKE_LOG"'
    for name, body in (FAKES | extra).items():
        (bin_ / name).write_text(f"#!/bin/sh\n{body}\n")
        (bin_ / name).chmod(0o755)
    for real in ("grep", "env", "chmod"):
        (bin_ / real).symlink_to(shutil.which(real))
    if chp:
        proxy = tmp_path / ".cache/lighting-explorer/node/node_modules/.bin/configurable-http-proxy"
        proxy.parent.mkdir(parents=True)
        proxy.write_text("#!/bin/sh\n")
        proxy.chmod(0o755)
    log = tmp_path / "log"
    log.touch()
    env = {"PATH": str(bin_), "FAKE_INSTALLED": " ".join(installed), "FAKE_UID": str(uid),
           "FAKE_VENV": "0" if venv_works else "1", "FAKE_LOG": str(log), "FAKE_BIN": str(bin_),
           "HOME": str(tmp_path)}
    done = subprocess.run([shutil.which("sh"), str(ROOT / "tools" / "setup-system"), *args], env=env,
                          capture_output=True, text=True, timeout=30, cwd=tmp_path)
    assert os.environ.get("PATH")                      # the real PATH was never touched
    return done.returncode, done.stdout + done.stderr, log.read_text().splitlines()


def test_setup_system_runs_no_apt_when_everything_is_there(tmp_path):
    code, out, log = _setup_system(tmp_path, "--test", installed=GL, chromium=True, chp=True)
    assert (code, log) == (0, [])
    assert "installed" in out


def test_setup_system_installs_what_is_missing_with_sudo_when_not_root(tmp_path):
    code, out, log = _setup_system(tmp_path, "--test", installed=["libgl1"], venv_works=False)
    missing = ["python3-venv", *(p for p in GL if p != "libgl1"), "chromium", "nodejs", "npm"]
    assert code == 0, out
    assert log == ["sudo", "apt-get update -qq", "sudo",
                   "apt-get install -y -qq --no-install-recommends " + " ".join(missing),
                   NPM_INSTALL.format(home=tmp_path)]          # as this user: no sudo


def test_setup_system_installs_the_hub_s_proxy_with_npm_alone_when_only_it_is_missing(tmp_path):
    code, out, log = _setup_system(tmp_path, "--test", installed=GL, chromium=True, npm=True)
    assert code == 0, out
    assert log == [NPM_INSTALL.format(home=tmp_path)]


def test_setup_system_without_test_installs_no_proxy(tmp_path):
    code, out, log = _setup_system(tmp_path, installed=GL, npm=True)
    assert (code, log) == (0, [])


def test_setup_system_as_root_needs_no_sudo_and_run_needs_no_chromium(tmp_path):
    code, out, log = _setup_system(tmp_path, installed=GL[1:], uid=0)
    assert code == 0, out
    assert log == ["apt-get update -qq", "apt-get install -y -qq --no-install-recommends libegl1"]
