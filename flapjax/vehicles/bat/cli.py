"""The bat's command-line section (filled in below)."""

from __future__ import annotations

HANDLERS: dict = {}
