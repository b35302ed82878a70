"""The examples of docs/python.md run, in order, as a reader runs them."""

from __future__ import annotations

import re
import warnings

import porl
from conftest import REPO

DOC = REPO / "docs" / "python.md"


def blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", DOC.read_text(), re.M | re.S)


def test_the_docs_have_examples():
    assert len(blocks()) >= 8


def test_the_examples_of_docs_python_md_run(monkeypatch, capsys):
    monkeypatch.chdir(REPO)
    namespace: dict = {"__name__": "__docs__"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", porl.PorlWarning)
        for k, code in enumerate(blocks()):
            exec(compile(code, f"{DOC}:block{k + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "pickup" in out and "porl::" in out


def test_the_rendered_picture_of_the_docs_is_the_one_made():
    text = DOC.read_text()
    picture = re.search(r"^```text\n(.*?)^```", text, re.M | re.S).group(1)
    env = porl.make(REPO / "domains" / "taxi.dom", render_mode="ansi")
    env.reset(seed=42)
    env.step(env.action_names.index("north"))
    assert env.render() == picture
