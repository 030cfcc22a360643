"""Shot-level jobs: read a USD shot, run a solver, write an override layer.

These are what the command line runs, and what pipeline scripts call directly.
"""
