"""The command line: the parser built from the commands' table (`commands`), progress on
stderr (`progress`), argument types (`types`) and the run of one command (`main`). Only
wiring: imports every room below it; nothing imports it but `__main__`.
"""

from .main import build_parser, main

__all__ = ["build_parser", "main"]
