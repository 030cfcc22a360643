"""Shared math over numpy arrays: quaternions, frames and sphere coordinates."""
