"""The Python examples of README.md and python/README.md run as written: each file's
```python blocks in order, in one namespace, in a temporary folder (they write files) that links the repository's robots/."""

import re

import pytest

import dexspace as ds
from conftest import ROOT

BLOCK = re.compile(r"```python\n(.*?)```", re.S)


@pytest.mark.parametrize("readme", ["README.md", "python/README.md"])
def test_python_blocks_run(readme, tmp_path, monkeypatch):
    blocks = BLOCK.findall((ROOT / readme).read_text(encoding="utf-8"))
    assert blocks, f"{readme} has Python examples"
    monkeypatch.chdir(tmp_path)
    # The examples run from the repository's root, where robots/ holds the robot files.
    (tmp_path / "robots").symlink_to(ROOT / "robots")
    namespace = {}
    for code in blocks:
        exec(compile(code, readme, "exec"), namespace)  # noqa: S102 - the README's own code
    # What the examples leave behind is what they say.
    assert isinstance(namespace["p"], ds.Plan) and isinstance(namespace["t"], ds.Trajectory)
    # Both save the viewer's page.
    assert (tmp_path / "view.html").read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
