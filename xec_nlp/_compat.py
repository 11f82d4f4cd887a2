"""The module paths of the flat layout before the subpackages, kept as deprecated aliases.

Room: *utilities*.  ``import xec_nlp.solver``, ``from xec_nlp.problems import
xec_problem``, ``from xec_nlp import fitting`` ... still work: each old path is a
module object in ``sys.modules`` that hands out the names of the modules the
code moved to, with a :class:`XECDeprecationWarning` naming the new path on
first use.  Nothing imports the new modules until a name is asked for.
"""

from __future__ import annotations

import importlib
import sys
import types
import warnings

#: old module (under ``xec_nlp``) -> the modules its names now live in, searched in order
MOVED = {
    "params": ("model.params",),
    "geometry": ("model.geometry",),
    "energy": ("model.energy",),
    "terms": ("model.terms",),
    "solution": ("model.solution",),
    "problems": ("transcribe.profile", "transcribe.cap", "transcribe.nlp"),
    "meniscus": ("transcribe.meniscus",),
    "kernels": ("transcribe.kernels",),
    "starts": ("transcribe.starts",),
    "ipopt": ("solve.ipopt",),
    "outcome": ("solve.outcome",),
    "tea": ("solve.manifold",),
    "solver": ("solve.api", "solve.xec_model", "solve.tea_model", "solve.ipopt"),
    "meniscus_model": ("solve.meniscus_model", "solve.api"),
    "continuation": ("analyse.continuation",),
    "landscape": ("analyse.landscape",),
    "bands": ("analyse.bands",),
    "reference": ("analyse.reference",),
    "fitting": ("measure.edge.levelled", "measure.fit.profile", "measure.fit.objective",
                "measure.fit.library", "testing.synthetic"),
    # the measurement room before its stages (read, edge, fit)
    "measure.microscope": ("measure.read.files",),
    "measure.segment": ("measure.read.segment",),
    "measure.field": ("measure.read.field",),
    "measure.edges": ("measure.edge.levelled",),
    "measure.substrate": ("measure.edge.substrate",),
    "measure.glass": ("measure.edge.glass",),
    "measure.contact": ("measure.edge.contact",),
    "measure.image": ("measure.edge.edge_map", "measure.fit.view"),
    "measure.objective": ("measure.fit.objective",),
    "measure.library": ("measure.fit.library",),
    "measure.start": ("measure.fit.start",),
    "measure.attempt": ("measure.fit.attempt",),
    "measure.uncertainty": ("measure.fit.uncertainty",),
    "measure.field_fit": ("measure.fit.field",),
    "measure.synthetic": ("testing.synthetic",),
}


class XECDeprecationWarning(DeprecationWarning):
    """A name was taken from a module path of the flat layout (see :data:`MOVED`)."""


class _MovedModule(types.ModuleType):
    """Stands for an old module path: looks names up in the modules that hold them now."""

    def __init__(self, package: str, old: str, targets: tuple):
        super().__init__(f"{package}.{old}", f"Deprecated alias of {', '.join(targets)}.")
        self.__dict__["_targets"] = tuple(f"{package}.{t}" for t in targets)
        self.__dict__["_warned"] = False

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        for target in self._targets:
            module = importlib.import_module(target)
            if hasattr(module, name):
                value = getattr(module, name)
                if not self._warned:
                    self.__dict__["_warned"] = True
                    home = getattr(value, "__module__", None)
                    home = home if isinstance(home, str) and home.startswith("xec_nlp.") else target
                    warnings.warn(f"{self.__name__} is deprecated: import {name} from {home} "
                                  "(or from xec_nlp itself where it is public)",
                                  XECDeprecationWarning, stacklevel=2)
                return value
        raise AttributeError(f"module {self.__name__!r} (moved to {', '.join(self._targets)}) "
                             f"has no attribute {name!r}")

    def __dir__(self):
        return sorted({n for t in self._targets for n in dir(importlib.import_module(t))})


def install(package: str) -> dict:
    """Register the aliases of :data:`MOVED` under ``package``; returns ``{old: alias}``."""
    aliases = {}
    for old, targets in MOVED.items():
        name = f"{package}.{old}"
        aliases[old] = sys.modules.setdefault(name, _MovedModule(package, old, targets))
    return aliases
