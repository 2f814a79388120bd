"""The ``flapjax`` command.

Each command group lives in its own module here with a ``register(subparsers)``
function; :data:`COMMAND_MODULES` lists them.  Human-readable tables by default
(degrees, mN, mN·mm), ``--json`` for SI documents with units named.  A
``ValueError`` (bad input) prints one line and exits with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

# flapjax.cli.presets adds the commands of the presets' own sections (Preset.cli)
COMMAND_MODULES = ("flapjax.cli.core", "flapjax.cli.analysis", "flapjax.cli.presets", "flapjax.cli.flight")


def _enable_compilation_cache() -> None:
    import jax

    cache = os.environ.get(
        "FLAPJAX_CACHE_DIR", os.path.join(os.path.expanduser("~"), ".cache", "flapjax", "xla")
    )
    try:
        os.makedirs(cache, exist_ok=True)
        jax.config.update("jax_compilation_cache_dir", cache)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    except OSError:
        pass


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="flapjax",
        description="Differentiable blade-element analysis of flapping- and revolving-wing MAVs.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _enable_compilation_cache()
    try:
        return int(args.func(args) or 0)
    except ValueError as err:
        msg = str(err).splitlines()[0] if str(err) else type(err).__name__
        print(f"flapjax {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
