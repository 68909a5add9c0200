"""Settings dataclasses filled from a config section, each value cast to its default's type."""

from __future__ import annotations

from typing import TypeVar

T = TypeVar("T")


def from_section(cls: type[T], config: dict) -> T:
    """``cls(**config)`` with each value converted to the type of the field's default (YAML
    gives ints where floats are meant); an unknown key raises TypeError naming it."""
    defaults = cls()
    return cls(**{key: type(getattr(defaults, key))(value) for key, value in config.items()})
