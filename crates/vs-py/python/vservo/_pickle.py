"""Pickling support: the native classes reduce to a call of `construct`
with their constructor's positional and keyword arguments."""

from __future__ import annotations

from typing import Any


def construct(cls: Any, args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
    """`cls(*args, **kwargs)` (pickle's reduce takes positional arguments only)."""
    return cls(*args, **kwargs)
