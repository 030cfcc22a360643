"""``python -m palooza`` runs the command line."""

from palooza.cli import main

main()
