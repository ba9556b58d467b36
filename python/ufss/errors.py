"""Errors the package reports to its users."""

from __future__ import annotations


class UfssError(Exception):
    """Bad input or a refused operation, with a message naming what and where.

    The command line prints the message and exits with status 2; no traceback.
    """
