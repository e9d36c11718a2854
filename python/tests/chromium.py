"""Headless Chromium for the viewer tests, run as crates/dexspace-cli/tests/external/view.rs
runs it: the same flags, the DOM dumped after a virtual time budget, console errors read
from its log on stderr.

Chromium is Debian's `chromium` (scripts/install-test-deps.sh installs it): found at
$DEXSPACE_CHROMIUM, /usr/bin/chromium or on the PATH. Without it the tests that need it
skip, naming how to get it, except under CI=true, where they fail.
"""

import os
import pathlib
import shutil
import subprocess

import pytest
from conftest import ROOT

# Window size (CSS px at device scale 1) and the browser time the page gets before the
# DOM is dumped (ms), as in tests/external/view.rs.
WIDTH, HEIGHT = 1280, 800
VIRTUAL_TIME_BUDGET_MS = 5000
# A browser run that takes longer than this has hung (s).
BROWSER_TIMEOUT_S = 180

# The flags, one a line: the file crates/dexspace-cli/tests/external/view.rs runs with.
FLAGS = (ROOT / "crates" / "dexspace-cli" / "tests" / "external" / "chromium-flags.txt").read_text().split()


def find() -> pathlib.Path:
    """Chromium's path; skips the test when it is missing (fails under CI=true)."""
    candidates = [os.environ.get("DEXSPACE_CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium")]
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return pathlib.Path(c)
    reason = (
        "chromium is missing (looked at $DEXSPACE_CHROMIUM, /usr/bin/chromium and the PATH): "
        "run scripts/install-test-deps.sh chromium as root, or apt-get install chromium"
    )
    if os.environ.get("CI") == "true":
        pytest.fail(reason + "; CI=true skips nothing")
    pytest.skip(reason)


def dump_dom(url: str, profile: pathlib.Path) -> subprocess.CompletedProcess:
    """Loads `url` and returns the run: the DOM on stdout, Chromium's log on stderr."""
    args = [
        str(find()),
        *FLAGS,
        f"--user-data-dir={profile}",
        f"--window-size={WIDTH},{HEIGHT}",
        f"--virtual-time-budget={VIRTUAL_TIME_BUDGET_MS}",
        "--dump-dom",
        url,
    ]
    run = subprocess.run(args, capture_output=True, text=True, timeout=BROWSER_TIMEOUT_S, check=False)
    assert run.returncode == 0, f"chromium failed ({run.returncode}) on {url}: {run.stderr}"
    return run


def console_errors(stderr: str) -> list:
    """Console messages Chromium logged as errors or uncaught exceptions."""
    return [
        line
        for line in stderr.splitlines()
        if ":CONSOLE" in line and ("uncaught" in line.lower() or "error" in line.lower())
    ]
