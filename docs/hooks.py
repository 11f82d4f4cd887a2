"""MkDocs hook: every public name of xec_nlp is documented in the API reference.

It also makes the home page: ``docs/index.md`` is the project's README, with its
links into ``docs/`` made relative to the site (one text for both).

The public names are the ``__all__`` of the package and of its rooms
(:data:`ROOMS`).  Each must have a docstring and be rendered by the reference
pages (``docs/api/*.md``): a ``::: name`` directive for the object itself or for
the module that defines it.  A name that is missing is a warning, which the
strict build (``mkdocs build --strict``, as CI runs it) turns into a failure.
"""
from __future__ import annotations

import importlib
import inspect
import logging
import pathlib
import re

log = logging.getLogger("mkdocs.plugins.xec_nlp_api")

ROOMS = ("xec_nlp", "xec_nlp.model", "xec_nlp.transcribe", "xec_nlp.solve", "xec_nlp.analyse",
         "xec_nlp.measure", "xec_nlp.cli")
DIRECTIVE = re.compile(r"^:::\s+([\w.]+)", re.M)

_rendered: set = set()


def on_pre_build(config):
    _rendered.clear()


def on_page_markdown(markdown, page, config, files):
    if page.file.src_uri == "index.md":
        readme = pathlib.Path(config["config_file_path"]).parent / "README.md"
        return readme.read_text().replace("](docs/", "](")
    if page.file.src_uri.startswith("api/"):
        _rendered.update(DIRECTIVE.findall(markdown))
    return markdown


def public_names():
    """``[(room, name, object)]`` for every name in a room's ``__all__``."""
    out = []
    for room in ROOMS:
        module = importlib.import_module(room)
        for name in getattr(module, "__all__", ()):
            if name.startswith("__"):
                continue
            out.append((room, name, getattr(module, name)))
    return out


def missing(rendered):
    """What the reference leaves out: ``[(room.name, reason)]``."""
    problems = []
    for room, name, obj in public_names():
        home = getattr(obj, "__module__", None) if not inspect.ismodule(obj) else obj.__name__
        qualified = f"{home}.{getattr(obj, '__qualname__', name)}" if home else None
        if not (inspect.getdoc(obj) or "").strip():
            problems.append((f"{room}.{name}", "has no docstring"))
        if not ({home, qualified, f"{room}.{name}"} & rendered):
            problems.append((f"{room}.{name}", f"is not in the API reference (no '::: {home}' "
                                               "or '::: <its name>' in docs/api/)"))
    return problems


def on_post_build(config):
    for name, reason in missing(_rendered):
        log.warning("public name %s %s", name, reason)
