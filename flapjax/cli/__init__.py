"""The ``flapjax`` command.

Each command group lives in its own module here with a ``register(subparsers)``
function; :data:`COMMAND_MODULES` lists them.  Human-readable tables by default
(degrees, mN, mN·mm), ``--json`` for SI documents with units named.

One error path: a usage error, a ``ValueError`` (bad input, an analysis that
did not converge), an ``OSError`` (a file that cannot be written) or a
``MemoryError`` prints one line ``flapjax COMMAND: error: …`` naming the
argument and its value, and exits with status 2.
"""

from __future__ import annotations

import importlib
import os
import sys

from flapjax import config
from flapjax.cli.common import Parser

# flapjax.cli.presets adds the commands of the presets' own sections (Preset.cli)
COMMAND_MODULES = ("flapjax.cli.core", "flapjax.cli.analysis", "flapjax.cli.presets", "flapjax.cli.flight",
                   "flapjax.cli.study", "flapjax.cli.parameters")


def _enable_compilation_cache() -> None:
    """JAX's persistent compilation cache in ``$FLAPJAX_CACHE_DIR`` (or ~/.cache/flapjax/xla).

    Set through JAX's environment variables, read when JAX is first imported,
    so that commands which never need JAX do not load it; through its config
    where JAX is already loaded (``main`` called from Python).
    """
    cache = os.environ.get(
        "FLAPJAX_CACHE_DIR", os.path.join(os.path.expanduser("~"), ".cache", "flapjax", "xla")
    )
    try:
        os.makedirs(cache, exist_ok=True)
    except OSError:
        return
    config.enable_compilation_cache(cache, 0.0)


def build_parser() -> Parser:
    parser = Parser(
        prog="flapjax",
        description="Differentiable blade-element analysis of flapping- and revolving-wing MAVs.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def error_line(err: BaseException) -> str:
    """One line for the user: the message's first line, the file for an ``OSError``."""
    if isinstance(err, OSError) and err.strerror:
        where = f"{err.filename}: " if err.filename else ""
        return f"{where}{err.strerror}"
    if isinstance(err, MemoryError):
        first = str(err).splitlines()[0] if str(err) else "the request does not fit in memory"
        return f"out of memory ({first}); ask for less (a shorter --duration, fewer --samples)"
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _enable_compilation_cache()
    try:
        return int(args.func(args) or 0)
    except (ValueError, OSError, MemoryError) as err:
        print(f"flapjax {args.command}: error: {error_line(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
