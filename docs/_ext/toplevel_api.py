"""Sphinx extension of the cartilage_fem docs: ``.. toplevel-api::``, the table of the top-level API.

The directive lists `cartilage_fem.__all__`, each name linked to the one place where it is
documented (the module that defines it, or the package that gathers it). The names are not
documented a second time under `cartilage_fem`, which would duplicate object descriptions. A
name of `__all__` documented nowhere is a warning (an error under ``-W``), so a new export needs
a home in api.rst.
"""

import sys

from docutils import nodes
from docutils.parsers.rst import Directive
from sphinx.util import logging
from sphinx.util.nodes import make_refnode

import cartilage_fem

logger = logging.getLogger(__name__)

class toplevel_api_ref(nodes.General, nodes.Inline, nodes.Element):  # noqa: N801 - docutils node
    """Placeholder for a link to a name of `cartilage_fem.__all__`, resolved once all is read."""


def _candidates(name):
    """Fully qualified names under which `cartilage_fem.<name>` may be documented, best first."""
    obj = getattr(cartilage_fem, name)
    if isinstance(obj, type(sys)):
        return [obj.__name__]
    found = []
    module = getattr(obj, "__module__", None)
    qualname = getattr(obj, "__qualname__", None)
    if isinstance(module, str) and isinstance(qualname, str) and module.startswith("cartilage_fem"):
        # the defining module, then each package above it that may re-export the name
        parts = module.split(".")
        found += [".".join([*parts[:i], qualname]) for i in range(len(parts), 1, -1)]
    else:  # data (TABLE_1): every loaded module of the package that holds the very object
        for modname, mod in sorted(sys.modules.items(), key=lambda kv: -kv[0].count(".")):
            if modname.startswith("cartilage_fem.") and vars(mod).get(name) is obj:
                found.append(f"{modname}.{name}")
    return found


def _summary(name):
    """First line of the docstring of `cartilage_fem.<name>` (empty when it has none of its own)."""
    obj = getattr(cartilage_fem, name)
    doc = getattr(obj, "__doc__", None) or ""
    if not isinstance(obj, (type, type(sys))) and not callable(obj):
        doc = ""  # data: its __doc__ is its class's
    return doc.strip().split("\n\n")[0].replace("\n", " ")


class TopLevelAPI(Directive):
    has_content = False

    def run(self):
        table = nodes.table(classes=["longtable"])
        group = nodes.tgroup(cols=2)
        table += group
        group += nodes.colspec(colwidth=30)
        group += nodes.colspec(colwidth=70)
        body = nodes.tbody()
        group += body
        for name in sorted(cartilage_fem.__all__, key=str.lower):
            row = nodes.row()
            ref = toplevel_api_ref(name=name, candidates=_candidates(name))
            ref += nodes.literal(name, name)
            row += nodes.entry("", nodes.paragraph("", "", ref))
            summary = _summary(name)
            row += nodes.entry("", nodes.paragraph(summary, summary))
            body += row
        return [table]


def _resolve_toplevel_refs(app, doctree, docname):
    objects = app.env.get_domain("py").objects
    for node in list(doctree.findall(toplevel_api_ref)):
        target = next((c for c in node["candidates"] if c in objects), None)
        if target is None:
            logger.warning(
                "cartilage_fem.%s (in __all__) is documented nowhere; tried %s",
                node["name"],
                ", ".join(node["candidates"]) or "no candidate",
                location=node,
            )
            node.replace_self(node.children)
            continue
        entry = objects[target]
        ref = make_refnode(app.builder, docname, entry.docname, entry.node_id, node.children, target)
        node.replace_self(ref)


def setup(app):
    app.add_node(toplevel_api_ref)
    app.add_directive("toplevel-api", TopLevelAPI)
    app.connect("doctree-resolved", _resolve_toplevel_refs)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
