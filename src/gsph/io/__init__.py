"""Snapshot input and output."""
from .snapshot import check, read, write, yt_load

__all__ = ["check", "read", "write", "yt_load"]
