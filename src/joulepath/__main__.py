"""``python -m joulepath`` runs the command line."""

from joulepath.cli import entry

entry()
