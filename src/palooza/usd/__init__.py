"""OpenUSD scene I/O: reading shots through ``pxr`` and writing results as override layers.

Every command reads the artist's file through :mod:`palooza.usd.stage` and writes a new
layer that sublayers it (:mod:`palooza.usd.layer`); the input is never modified.
"""
