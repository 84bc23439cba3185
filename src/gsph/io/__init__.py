"""Snapshot input and output."""
from .snapshot import read, write

__all__ = ["read", "write"]
