"""Commands a preset contributes, and the handlers it gives generic commands.

A preset's registry entry may name its command-line section (``Preset.cli``,
a module path).  The section is data (:mod:`flapjax.outputs`): ``COMMANDS``, the
:class:`~flapjax.outputs.Command` s that :func:`register` renders as sub-commands
(the vehicle argument defaulting to the preset), and ``HANDLERS``, the preset's
own function for a generic command, which :func:`handler` returns and the
generic command then calls instead of its own body (``NotImplemented`` from it:
the generic body runs after all).  Nothing here knows any vehicle by name.
"""

from __future__ import annotations

import importlib

from flapjax.vehicles import registry


def _section(preset):
    return None if preset.cli is None else importlib.import_module(preset.cli)


def register(sub):
    for preset in registry.presets():
        section = _section(preset)
        for command in getattr(section, "COMMANDS", ()):
            p = sub.add_parser(command.name, help=f"{preset.name}: {command.help}")
            p.add_argument("vehicle", nargs="?", default=preset.name,
                           help=f"preset name (only {preset.name})")
            for opt in command.options:
                p.add_argument(*opt.flags, **opt.settings)
            p.set_defaults(func=_only(preset.name, command))


def _only(name, command):
    """``command.handler``, refusing any vehicle but the preset that declares it."""
    def run(args):
        if args.vehicle != name:
            raise ValueError(f"{command.name} is defined for {name} only, got vehicle "
                             f"{args.vehicle!r}")
        return command.handler(args)

    return run


def handler(vehicle_name: str, command: str):
    """The preset's own function for ``command``, or ``None`` (unknown names included)."""
    if vehicle_name not in registry.names():
        return None
    section = _section(registry.preset(vehicle_name))
    return None if section is None else getattr(section, "HANDLERS", {}).get(command)


#: the controllers every flapper's generic ``simulate`` takes
GENERIC_CONTROLLERS = ("none", "lqr")


def _sections():
    for preset in registry.presets():
        section = _section(preset)
        if section is not None:
            yield preset.name, section


def _dest(opt) -> str:
    return opt.settings.get("dest") or opt.flags[0].lstrip("-").replace("-", "_")


def simulate_options():
    """``[(preset name, Option)]``: the options presets add to ``simulate`` (section
    ``SIMULATE_OPTIONS``), each once."""
    seen, out = set(), []
    for name, section in _sections():
        for opt in getattr(section, "SIMULATE_OPTIONS", ()):
            if opt.flags[0] not in seen:
                seen.add(opt.flags[0])
                out.append((name, opt))
    return out


def controllers(vehicle_name: str | None = None):
    """The controllers of ``vehicle_name``'s ``simulate`` (section ``CONTROLLERS``, default
    the generic ones), or with ``None`` every controller any preset names."""
    if vehicle_name is not None:
        section = dict(_sections()).get(vehicle_name)
        return tuple(getattr(section, "CONTROLLERS", GENERIC_CONTROLLERS))
    names = list(GENERIC_CONTROLLERS)
    for _, section in _sections():
        names += [c for c in getattr(section, "CONTROLLERS", ()) if c not in names]
    return tuple(names)


def check_simulate(args) -> None:
    """Refuse, before any work, a controller or an option that ``args.vehicle`` does not take,
    naming the presets that do."""
    own = dict(_sections()).get(args.vehicle)
    takes = controllers(args.vehicle)
    if args.controller is not None and args.controller not in takes:
        owners = [n for n, s in _sections() if args.controller in getattr(s, "CONTROLLERS", ())]
        raise ValueError(f"--controller {args.controller} is not {args.vehicle}'s (it takes "
                         f"{', '.join(takes)}); {args.controller} flies "
                         f"{', '.join(owners) or 'no preset'}")
    mine = {opt.flags[0] for opt in getattr(own, "SIMULATE_OPTIONS", ())}
    for _, opt in simulate_options():
        dest = _dest(opt)
        value = getattr(args, dest, None)
        if opt.flags[0] not in mine and value != opt.settings.get("default"):
            owners = [n for n, s in _sections()
                      if opt.flags[0] in {o.flags[0] for o in getattr(s, "SIMULATE_OPTIONS", ())}]
            given = opt.flags[0] if value is True else f"{opt.flags[0]} {value}"
            raise ValueError(f"{given}: an option of {', '.join(owners)}'s simulate "
                             f"({opt.settings.get('help', '')}); {args.vehicle} does not take it")
