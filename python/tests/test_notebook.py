"""examples/quickstart.ipynb, run by nbclient as a user runs it (load, lock, map, plan,
follow, show): its last cell's output must hold the viewer, an iframe whose `srcdoc` is
the page `dexspace view` writes for the same files, and that output must load in
headless Chromium with the page inside reporting `ready` and no console error.

nbclient and ipykernel come with the test venv (scripts/python-tests.sh); without them
the tests skip, except under CI=true, where they fail.
"""

import json
import sys

import numpy as np
import pytest

import chromium
import pages
from conftest import ROOT, need

NOTEBOOK = ROOT / "examples" / "quickstart.ipynb"
# Seconds a notebook cell may take: the coarse map builds in well under one.
CELL_TIMEOUT_S = 120
# The arm's points and arc lengths (m) as the page stores them, float32: the CLI's come
# from joint values read back from its CSV in degrees, so they may differ by a few float32
# steps (about 1e-6 m at the arm's 12 m reach).
FLOAT32_POINTS_ATOL = 1e-5


# The kernel the test runs the notebook in: this venv's Python, under a name of its
# own, so a `python3` kernelspec of the user's elsewhere is never picked instead.
KERNEL = "dexspace-test-venv"


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    """The notebook after a run by nbclient (this venv's Python as the kernel, in a temp folder)."""
    nbformat, nbclient = need("nbformat"), need("nbclient")
    need("ipykernel")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    # The stored notebook carries no outputs: the viewer page is ~1 MB.
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")
    jupyter = tmp_path_factory.mktemp("jupyter")
    spec = jupyter / "kernels" / KERNEL
    spec.mkdir(parents=True)
    argv = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    (spec / "kernel.json").write_text(json.dumps({"argv": argv, "display_name": KERNEL, "language": "python"}))
    cwd = tmp_path_factory.mktemp("notebook")
    with pytest.MonkeyPatch.context() as env:
        env.setenv("JUPYTER_PATH", str(jupyter))
        client = nbclient.NotebookClient(nb, timeout=CELL_TIMEOUT_S, kernel_name=KERNEL,
                                         resources={"metadata": {"path": str(cwd)}})
        client.execute()
    return nb


def viewer_output(nb) -> str:
    last = [c for c in nb.cells if c.cell_type == "code"][-1]
    html = [o["data"]["text/html"] for o in last.outputs if "text/html" in o.get("data", {})]
    assert len(html) == 1, f"one HTML output in the last cell, got {last.outputs}"
    return html[0]


def test_every_cell_runs_and_the_story_holds(executed):
    code = [c for c in executed.cells if c.cell_type == "code"]
    errors = [o for c in code for o in c.outputs if o["output_type"] == "error"]
    assert not errors, errors
    text = "".join(o.get("text", "") for c in code for o in c.outputs if o["output_type"] == "stream")
    assert "DexterityMap(robot='paper-7r', dof=6, voxel=2, attitudes='euler:120'" in text
    assert "followed=True" in text and "solver analytic" in text


def test_the_output_cell_holds_the_page_of_dexspace_view(executed, coarse_cli):
    frames = pages.iframes(viewer_output(executed))
    assert len(frames) == 1 and "srcdoc" in frames[0]
    page = frames[0]["srcdoc"]
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    cli_page = open(coarse_cli["page"], encoding="utf-8").read()
    assert pages.title(page) == pages.title(cli_page) == "dexspace viewer: paper-7r, joint 6 locked at 149°"
    mine, cli = pages.payload(page), pages.payload(cli_page)
    # The same map and plan, byte for byte; the plan's label is the CLI's file stem.
    for key in ["format", "robot", "voxel", "mean_dexterity", "bounds", "colormap", "attitudes", "cubes"]:
        assert mine[key] == cli[key], key
    assert [p["name"] for p in mine["plans"]] == ["plan 1"] and [p["name"] for p in cli["plans"]] == ["plan"]
    assert mine["plans"][0]["points"] == cli["plans"][0]["points"]
    assert mine["plans"][0]["length"] == pytest.approx(cli["plans"][0]["length"], abs=1e-12)
    # The arm along the trajectory: the CLI read it back from its CSV (degrees).
    a, b = mine["trajectory"], cli["trajectory"]
    for key in ["joint_labels", "revolute", "locked", "samples", "points_per_sample"]:
        assert a[key] == b[key], key
    assert a["locked"] == [5] and a["samples"] > 100
    np.testing.assert_allclose(pages.floats(a["points"]), pages.floats(b["points"]), atol=FLOAT32_POINTS_ATOL)
    np.testing.assert_allclose(pages.floats(a["s"]), pages.floats(b["s"]), atol=FLOAT32_POINTS_ATOL)


# Waits for the iframe's page to report its state (`data-status` on its body, set by
# the viewer) and copies it, with its #errors text, to the outer page's body.
FRAME_PROBE = """
<script>
(function poll() {
  var frame = document.querySelector('iframe');
  var doc = frame && frame.contentDocument;
  var status = doc && doc.body && doc.body.dataset.status;
  if (status === 'ready' || status === 'error') {
    document.body.dataset.frameStatus = status;
    document.getElementById('frame-errors').textContent = doc.getElementById('errors').textContent;
  } else {
    setTimeout(poll, 50);
  }
})();
</script>
"""


def test_the_output_loads_in_headless_chromium_without_console_errors(executed, tmp_path):
    chromium.find()
    output = viewer_output(executed)
    wrapper = tmp_path / "cell.html"
    wrapper.write_text(
        '<!DOCTYPE html><html><head><meta charset="utf-8"></head><body data-frame-status="waiting">'
        + output + '<pre id="frame-errors"></pre>' + FRAME_PROBE + "</body></html>",
        encoding="utf-8",
    )
    run = chromium.dump_dom(wrapper.as_uri(), tmp_path / "profile")
    assert chromium.console_errors(run.stderr) == []
    dom = run.stdout
    status = dom.split('data-frame-status="', 1)[1].split('"', 1)[0]
    errors = dom.split('<pre id="frame-errors">', 1)[1].split("</pre>", 1)[0]
    assert (status, errors) == ("ready", ""), dom[-2000:]
