"""The interactive viewer: exports a shot's ground patches, actors and contact gaps for
the browser bundle (built from ``viewer/`` into ``static/``) and serves them locally.
"""
