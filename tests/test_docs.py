"""The API documentation builds with Sphinx without a single warning.

The docs build is part of CI through this test: a docstring that docutils cannot parse (an
unexpected indentation, ``|x|`` read as a substitution, an unclosed ``*``), a module of api.rst
that no longer imports, a name of `cartilage_fem.__all__` documented nowhere, or a broken
toctree or heading in docs/*.md fails the tests, instead of silently rotting the docs.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

pytest.importorskip("sphinx", reason="the docs build needs the `test` extra (sphinx, myst-parser)")
pytest.importorskip("myst_parser", reason="the docs build needs the `test` extra (sphinx, myst-parser)")


def test_docs_build_without_warnings(tmp_path):
    """`sphinx -W --keep-going -b html docs <tmp>` exits 0, and the API page has the API in it."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    out = tmp_path / "html"
    result = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(DOCS), str(out)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=300, check=False,
    )
    assert result.returncode == 0, f"the docs build failed:\n{result.stderr}\n{result.stdout}"

    api = (out / "api.html").read_text(encoding="utf-8")
    for name in ("FRPVESMaterial", "BiphasicProblem", "swell_to_equilibrium", "damage_from_history"):
        assert name in api, f"{name} is not on the API page"
    # documented once, where it is defined, and linked from the table of the top-level API
    assert 'id="cartilage_fem.materials.frpves.FRPVESMaterial"' in api
    assert 'href="#cartilage_fem.materials.frpves.FRPVESMaterial"' in api
    for page in ("index.html", "model.html", "verification.html", "validation.html"):
        assert (out / page).is_file(), f"{page} was not built"
    # the notebooks (demos/notebooks, percent format) as pages: their text and their code
    for name, title in (("confined_compression", "Confined compression"),
                        ("damage_localisation", "Local versus non-local damage"),
                        ("indentation_study", "The indentation study")):
        page = (out / "demos" / f"{name}.html").read_text(encoding="utf-8")
        assert f"<h1>{title}" in page and "highlight-python" in page, name
