"""``python -m beaver_cas`` runs the command-line interface."""

from .cli import main

main()
