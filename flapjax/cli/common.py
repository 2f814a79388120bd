"""What every command group shares: the vehicle argument, loading a preset, output paths,
a progress bar, and the one error path (:class:`CLIError`, one line, exit status 2).

Nothing here imports JAX; a command imports the analyses it runs.
"""

from __future__ import annotations

import argparse

from flapjax.outputs import (  # noqa: F401  (the commands' shared toolkit, re-exported)
    FIGURE_FORMATS,
    UsageError,
    add_plot_arg,
    figure_file,
    output_dir,
    output_file,
    positive_int,
    progress_bar,
    time_progress,
)
from flapjax.vehicles import registry

#: a bad argument (one line ``flapjax COMMAND: error: …``, exit status 2)
CLIError = UsageError


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (the message), exit status 2, like every error."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def add_vehicle_arg(p, default="hawkmoth"):
    p.add_argument("vehicle", nargs="?", default=default, help=f"preset name (default {default})")
    p.add_argument("--strips", type=positive_int, default=None,
                   help="blade-element strips per wing, count (preset default)")
    p.add_argument("--samples", type=positive_int, default=128,
                   help="quadrature samples per wingbeat, count (default 128)")
    p.add_argument("--json", action="store_true", help="print a JSON document in SI units")


load_vehicle = registry.from_args


def require_section(vehicle_name: str, command: str) -> None:
    """Refuse ``command`` before any work if the preset does not list it among its sections."""
    sections = registry.preset(vehicle_name).sections
    if sections and command not in sections:
        raise CLIError(f"{command} is not defined for {vehicle_name} (its commands: "
                       f"{', '.join(sections)})")


