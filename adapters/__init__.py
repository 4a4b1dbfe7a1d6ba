"""Adapters: turn a source's samples into HDE intervals (no I/O)."""
