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


def memory(size: int | str | None) -> int | None:
    """A memory budget as porl's ``--max-memory`` takes it: bytes, or a
    string with K, M, G or T (powers of 1024); ``None`` for the machine's
    default."""
    if size is None:
        return None
    if isinstance(size, bool) or not isinstance(size, (int, str)):
        raise TypeError("max_memory is a number of bytes or a size such as '512M'")
    if isinstance(size, str):
        text = size.strip()
        shift = {"K": 10, "M": 20, "G": 30, "T": 40}.get(text[-1:].upper(), 0)
        digits = text[:-1] if shift else text
        if not digits.strip().isdigit():
            raise ValueError(f"{size!r} is not a size: write bytes, or a number with K, M, G or T")
        size = int(digits) << shift
    if size < 1:
        raise ValueError("max_memory must be at least 1 byte")
    return size


def load(
    path: DomainLike | None = None,
    *,
    domain: str | None = None,
    set: Mapping[str, float] | None = None,
    max_states: int | None = None,
    max_memory: int | str | None = None,
    stacklevel: int = 3,
) -> _porl.Domain:
    """Compile a domain once. Warnings of the front end become
    :class:`PorlWarning`; errors raise :class:`PorlError`.

    ``max_states`` (default ``DEFAULT_STATE_LIMIT``) and ``max_memory``
    (bytes or ``"512M"``; default three quarters of the machine's memory)
    are the limits of everything asked of the domain, as ``--max-states``
    and ``--max-memory`` are for the command line."""
    limits = (max_states, max_memory)
    if isinstance(path, _porl.Domain):
        if set or limits != (None, None):
            raise ValueError(
                "set, max_states and max_memory apply when a domain is compiled, not to a loaded one"
            )
        return path
    inner = getattr(getattr(path, "unwrapped", None), "domain", None)
    if isinstance(inner, _porl.Domain):
        return load(inner, set=set, max_states=max_states, max_memory=max_memory)
    if (path is None) == (domain is None):
        raise TypeError("give the path of a .dom file, or domain= the name of a bundled one")
    states = _porl.DEFAULT_STATE_LIMIT if max_states is None else int(max_states)
    if states < 0:
        raise ValueError("max_states must be at least 0")
    budget = memory(max_memory)
    if domain is not None:
        d = _porl.Domain.bundled(domain, overrides(set), states, budget)
    else:
        d = _porl.Domain.load(os.fspath(path), overrides(set), states, budget)
    if d.warnings is not None:
        text, _codes = d.warnings
        warnings.warn(PorlWarning(text), stacklevel=stacklevel)
    return d
