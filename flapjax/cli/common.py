"""What every command group shares: the vehicle argument, loading a preset, output paths,
a progress bar, and the one error path (:class:`CLIError`, one line, exit status 2).

Nothing here imports JAX; a command imports the analyses it runs.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from flapjax.vehicles import registry


class CLIError(ValueError):
    """A bad argument: printed as one line ``flapjax COMMAND: error: …``, exit status 2."""


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (the message), exit status 2, like every error."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def positive_int(text):
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {n}")
    return n


#: figure formats the writer knows by suffix (matplotlib's Agg canvas); no suffix: PNG
FIGURE_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp",
                  "pgf", "raw", "rgba")


def figure_file(text) -> Path:
    """``--plot``'s type: a path whose suffix names a figure format (checked while parsing)."""
    path = Path(text)
    suffix = path.suffix[1:].lower()
    if suffix and suffix not in FIGURE_FORMATS:
        raise argparse.ArgumentTypeError(
            f"{text}: unknown figure format {path.suffix!r}; use one of "
            f"{', '.join('.' + f for f in FIGURE_FORMATS)} (no suffix: PNG)")
    return path


def add_plot_arg(p, what: str = "a figure"):
    """``--plot FILE``: write ``what`` to FILE (the format from its suffix; the folder must exist)."""
    p.add_argument("--plot", type=figure_file, default=None, metavar="FILE",
                   help=f"write {what} to this file (format from the suffix: .png, .pdf, .svg, "
                        "…; the folder must exist)")


def add_vehicle_arg(p, default="hawkmoth"):
    p.add_argument("vehicle", nargs="?", default=default, help=f"preset name (default {default})")
    p.add_argument("--strips", type=positive_int, default=None,
                   help="blade-element strips per wing, count (preset default)")
    p.add_argument("--samples", type=positive_int, default=128,
                   help="quadrature samples per wingbeat, count (default 128)")
    p.add_argument("--json", action="store_true", help="print a JSON document in SI units")


def load_vehicle(args):
    kwargs = {} if args.strips is None else {"n_strips": args.strips}
    return registry.get(args.vehicle, **kwargs)


def require_section(vehicle_name: str, command: str) -> None:
    """Refuse ``command`` before any work if the preset does not list it among its sections."""
    sections = registry.preset(vehicle_name).sections
    if sections and command not in sections:
        raise CLIError(f"{command} is not defined for {vehicle_name} (its commands: "
                       f"{', '.join(sections)})")


def output_file(path, option: str) -> Path | None:
    """Check before the work that ``path`` can be written; its folder must exist."""
    if path is None:
        return None
    path = Path(path)
    folder = path.parent
    if path.is_dir():
        raise CLIError(f"{option} {path}: is a folder; give a file name")
    if not folder.exists():
        raise CLIError(f"{option} {path}: folder {folder} does not exist (create it first)")
    if not folder.is_dir():
        raise CLIError(f"{option} {path}: {folder} is a file, not a folder")
    _probe(folder, f"{option} {path}")
    return path


def _probe(folder: Path, what: str) -> None:
    """Write and remove a scratch file in ``folder``: permissions alone do not tell (/proc, root)."""
    try:
        with tempfile.TemporaryFile(dir=folder, prefix=".flapjax-probe-"):
            pass
    except OSError as err:
        raise CLIError(f"{what}: cannot write in {folder} ({err.strerror})") from None


def output_dir(path, option: str) -> Path:
    """An output folder: an existing folder, or created (and said so on stderr)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise CLIError(f"{option} {path}: is a file, not a folder")
    if not path.exists():
        try:
            path.mkdir(parents=True)
        except OSError as err:
            raise CLIError(f"{option} {path}: cannot create the folder ({err.strerror})") from None
        print(f"created folder {path}", file=sys.stderr)
    _probe(path, f"{option} {path}")
    return path


def progress_bar(total, desc, unit="pt"):
    """A tqdm bar on a terminal (with ETA); elsewhere a single summary line when it closes."""
    from flapjax.cli.progress import Progress

    return Progress(total, desc, unit=unit)


def time_progress(bar):
    """``simulate``'s ``progress(done, total)`` (s) moving ``bar`` in ms of simulated time,
    its stage turning to "integrating" at the first report."""
    def progress(done, total):
        if bar.n == 0:
            bar.stage("integrating")
        bar.set(round(min(done, total) * 1000))

    return progress
