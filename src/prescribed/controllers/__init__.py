"""Attitude control laws. Each law is a pure compiled function plus a frozen parameter object."""

from .open_loop import ZeroTorque
from .paper_ppt import AfterTs, PaperPPT

Controller = PaperPPT | ZeroTorque

__all__ = ["AfterTs", "Controller", "PaperPPT", "ZeroTorque"]
