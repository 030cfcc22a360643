"""``python -m palooza`` runs the command line."""

from palooza.apps.cli import main

main()
