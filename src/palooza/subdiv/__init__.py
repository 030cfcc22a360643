"""Catmull-Clark limit surfaces with OpenUSD / OpenSubdiv semantics.

Layers, as in OpenSubdiv: subdivision rules, topology, patches (the representation
shared by CPU evaluation, queries and the viewer's vertex shader), evaluation, queries.
"""
