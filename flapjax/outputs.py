"""What commands share below the command line: output paths checked before the work,
atomic files and figures, progress, and a command's options declared as data.

Every file is written atomically (to a temporary file in the same folder, then
renamed), so a failure never leaves a half-written result; it gets the
permissions of any new file (``0666`` less the umask).  The folder must exist:
a missing one is an error naming it, never created silently, and an ``OSError``
names the file asked for, not the temporary one.

A preset's command-line section (``Preset.cli``) is data built from these:
``COMMANDS``, a tuple of :class:`Command` (name, help, handler, :class:`Option`
list) that :mod:`flapjax.cli.presets` turns into sub-commands, and ``HANDLERS``,
the preset's own functions for generic commands (a handler returning
``NotImplemented`` hands the command back to the generic one).  So a vehicle
package never imports :mod:`flapjax.cli` or :mod:`flapjax.report`.  Nothing here
imports JAX.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

from flapjax.text import dumps


class Option(NamedTuple):
    """One argument of a command: ``argparse``'s ``add_argument(*flags, **settings)``."""

    flags: tuple[str, ...]
    settings: dict


def option(*flags: str, **settings) -> Option:
    return Option(tuple(flags), dict(settings))


class Command(NamedTuple):
    """A command a preset adds: ``flapjax NAME [VEHICLE] [options]`` runs ``handler(args)``;
    the vehicle argument defaults to (and names) the preset that declares it."""

    name: str
    help: str
    handler: Callable
    options: tuple[Option, ...] = ()


JSON_OPTION = option("--json", action="store_true", help="print a JSON document in SI units")


def _new_file_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _naming(err: OSError, path: Path) -> OSError:
    return type(err)(err.errno, err.strerror, str(path))


@contextlib.contextmanager
def atomic_path(path, suffix=""):
    """Yield a temporary path beside ``path``; rename onto ``path`` only on success."""
    path = Path(path)
    if not path.parent.is_dir():
        what = "is not a folder" if path.parent.exists() else "does not exist"
        raise FileNotFoundError(errno.ENOENT, f"folder {path.parent} {what}", str(path))
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", str(path))
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    except OSError as err:
        raise _naming(err, path) from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, _new_file_mode())
        os.replace(tmp, path)
    except OSError as err:
        raise _naming(err, path) from None
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_text(path, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_json(path, doc) -> Path:
    """Strict JSON (:func:`flapjax.text.dumps`): a non-finite number is ``null``, its reason
    listed under ``"null_reasons"``."""
    return write_text(path, dumps(doc, indent=2) + "\n")


def save_figure(fig, path) -> Path:
    """Write ``fig`` (200 dpi for raster formats, tight bounding box) and close it."""
    from flapjax.figures import STYLE, pyplot

    plt = pyplot()
    suffix = Path(path).suffix or ".png"
    try:  # under the style: colours named "C0" … resolve when drawn
        with plt.style.context(STYLE), atomic_path(path, suffix=suffix) as tmp:
            fig.savefig(tmp, dpi=200, bbox_inches="tight")
    finally:
        plt.close(fig)
    return Path(path)


class UsageError(ValueError):
    """A bad argument: the command prints it as one line ``flapjax COMMAND: error: …``, exit status 2."""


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


def plot_option(what: str = "a figure") -> Option:
    """``--plot FILE``: write ``what`` to FILE (the format from its suffix; the folder must exist)."""
    return option("--plot", type=figure_file, default=None, metavar="FILE",
                  help=f"write {what} to this file (format from the suffix: .png, .pdf, .svg, "
                       "…; the folder must exist)")


def add_plot_arg(p, what: str = "a figure"):
    """Add :func:`plot_option` to the parser ``p``."""
    o = plot_option(what)
    p.add_argument(*o.flags, **o.settings)


def output_file(path, option: str) -> Path | None:
    """Check before the work that ``path`` can be written; its folder must exist."""
    if path is None:
        return None
    path = Path(path)
    folder = path.parent
    if path.is_dir():
        raise UsageError(f"{option} {path}: is a folder; give a file name")
    if not folder.exists():
        raise UsageError(f"{option} {path}: folder {folder} does not exist (create it first)")
    if not folder.is_dir():
        raise UsageError(f"{option} {path}: {folder} is a file, not a folder")
    _probe(folder, f"{option} {path}")
    return path


def _probe(folder: Path, what: str) -> None:
    """Write and remove a scratch file in ``folder``: permissions alone do not tell (/proc, root)."""
    try:
        with tempfile.TemporaryFile(dir=folder, prefix=".flapjax-probe-"):
            pass
    except OSError as err:
        raise UsageError(f"{what}: cannot write in {folder} ({err.strerror})") from None


def output_dir(path, option: str) -> Path:
    """An output folder: an existing folder, or created (and said so on stderr)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option} {path}: is a file, not a folder")
    if not path.exists():
        try:
            path.mkdir(parents=True)
        except OSError as err:
            raise UsageError(f"{option} {path}: cannot create the folder ({err.strerror})") from None
        print(f"created folder {path}", file=sys.stderr)
    _probe(path, f"{option} {path}")
    return path


def progress_bar(total, desc, unit="pt"):
    """A tqdm bar on a terminal (with ETA); elsewhere a single summary line when it closes."""
    from flapjax.progress import Progress

    return Progress(total, desc, unit=unit)


def time_progress(bar):
    """``simulate``'s ``progress(done, total)`` (s) moving ``bar`` in ms of simulated time,
    its stage turning to "integrating" at the first report."""
    def progress(done, total):
        if bar.n == 0:
            bar.stage("integrating")
        bar.set(round(min(done, total) * 1000))

    return progress
