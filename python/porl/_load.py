"""Loading a domain: a ``.dom`` file, a bundled domain, or one already loaded."""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping
from typing import Any, Union

from . import _porl
from ._errors import PorlWarning

#: What names a domain: a path to a ``.dom`` file, an environment made by
#: porl, or a loaded :class:`porl._porl.Domain`.
DomainLike = Union[str, "os.PathLike[str]", Any]


def overrides(set: Mapping[str, float] | None) -> list[tuple[str, float]]:
    """``{"slip": 0}`` as the ``--set`` list of the library."""
    if set is None:
        return []
    if not isinstance(set, Mapping):
        raise TypeError("set is a mapping from constant names to numbers: {'slip': 0}")
    return [(str(k), float(v)) for k, v in set.items()]


def load(
    path: DomainLike | None = None,
    *,
    domain: str | None = None,
    set: Mapping[str, float] | None = None,
    stacklevel: int = 3,
) -> _porl.Domain:
    """Compile a domain once. Warnings of the front end become
    :class:`PorlWarning`; errors raise :class:`PorlError`."""
    if isinstance(path, _porl.Domain):
        if set:
            raise ValueError("set applies when a domain is compiled, not to a loaded one")
        return path
    inner = getattr(getattr(path, "unwrapped", None), "domain", None)
    if isinstance(inner, _porl.Domain):
        return load(inner, set=set)
    if (path is None) == (domain is None):
        raise TypeError("give the path of a .dom file, or domain= the name of a bundled one")
    if domain is not None:
        d = _porl.Domain.bundled(domain, overrides(set))
    else:
        d = _porl.Domain.load(os.fspath(path), overrides(set))
    if d.warnings is not None:
        text, _codes = d.warnings
        warnings.warn(PorlWarning(text), stacklevel=stacklevel)
    return d
