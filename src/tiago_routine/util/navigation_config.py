"""config/navigation.yaml, read once (one source for every navigation number)."""

from __future__ import annotations

import functools

import yaml

from tiago_routine.util.paths import config_file


@functools.cache
def load_navigation_config() -> dict:
    return yaml.safe_load(config_file("navigation.yaml").read_text())
