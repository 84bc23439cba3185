"""Snapshot input and output."""
from ..units import quantity
from .series import open_series
from .snapshot import check, read, write, yt_load

__all__ = ["check", "open_series", "quantity", "read", "write", "yt_load"]
