"""Sphinx extension of the cartilage_fem docs: jupytext percent-format notebooks as pages.

`demos/notebooks/*.py` (linked into the docs as `docs/demos`) are read as MyST Markdown: a
``# %% [markdown]`` cell's comment lines become the page's text, a ``# %%`` cell becomes a Python
code block, and the jupytext header goes. The pages show the code and the text, not the
outputs: the notebooks are not run by the docs build (the tests run them as scripts).
"""

import re

from myst_parser.parsers.sphinx_ import MystParser

CELL = re.compile(r"^# %%(.*)$", flags=re.M)


def percent_to_markdown(text: str) -> str:
    """The MyST Markdown of a percent-format script: text cells uncommented, code cells fenced."""
    text = re.sub(r"\A# ---\n(?:#.*\n)*?# ---\n", "", text)  # the jupytext header
    parts = CELL.split(text)
    blocks = []
    for marker, body in zip(parts[1::2], parts[2::2]):
        body = body.strip("\n")
        if "[markdown]" in marker:
            lines = body.splitlines()
            blocks.append("\n".join(line[2:] if line.startswith("# ") else line.lstrip("#") for line in lines))
        elif body.strip():
            blocks.append(f"```python\n{body}\n```")
    return "\n\n".join(blocks) + "\n"


class PercentNotebookParser(MystParser):
    """MyST's parser on the Markdown of a percent-format notebook."""

    supported = ("percent_notebook",)

    def parse(self, inputstring: str, document) -> None:
        super().parse(percent_to_markdown(inputstring), document)


def setup(app):
    app.add_source_suffix(".py", "percent_notebook")
    app.add_source_parser(PercentNotebookParser)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
