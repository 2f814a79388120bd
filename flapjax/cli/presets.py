"""Commands a preset contributes, and the handlers it gives generic commands.

A preset's registry entry may name its command-line section (``Preset.cli``,
a module path).  :func:`register` adds that module's commands to the parser;
:func:`handler` returns the function a preset declares for a generic command
(``HANDLERS[command]``), which the generic command then calls instead of its
own body.  Nothing here knows any vehicle by name.
"""

from __future__ import annotations

import importlib

from flapjax.vehicles import registry


def _section(preset):
    return None if preset.cli is None else importlib.import_module(preset.cli)


def register(sub):
    for preset in registry.presets():
        section = _section(preset)
        if section is not None and hasattr(section, "register"):
            section.register(sub)


def handler(vehicle_name: str, command: str):
    """The preset's own function for ``command``, or ``None`` (unknown names included)."""
    if vehicle_name not in registry.names():
        return None
    section = _section(registry.preset(vehicle_name))
    return None if section is None else getattr(section, "HANDLERS", {}).get(command)
