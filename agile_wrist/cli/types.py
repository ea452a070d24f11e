"""Argument types of the command line: each refuses a bad value with a sentence."""

from __future__ import annotations

import argparse

import numpy as np


def int_at_least(low: int, high: int = 1_000_000):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text[:40]!r}") from None
        if value < low or value > high:
            raise argparse.ArgumentTypeError(
                f"expected an integer from {low} to {high:,}, got {value}"
            )
        return value

    return parse


def finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not np.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def angle_deg(text: str) -> float:
    value = finite(text)
    if abs(value) > 360:
        raise argparse.ArgumentTypeError(f"expected an angle within +-360 deg, got {value:g}")
    return value


def tilt(text: str) -> float:
    value = finite(text)
    if not 0 < value <= 180:
        raise argparse.ArgumentTypeError(f"expected a tilt in (0, 180] degrees, got {value:g}")
    return value


def size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, got {text!r}") from None
    if w < 64 or h < 64 or w > 8192 or h > 8192:
        raise argparse.ArgumentTypeError(f"between 64x64 and 8192x8192 pixels, got {text!r}")
    return w, h


class Help(argparse.RawDescriptionHelpFormatter):
    """Help with each option's default, where it has one (not for flags or required options)."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if default in (None, False, argparse.SUPPRESS) or "%(default)" in text or action.required:
            return text
        if isinstance(default, (list, tuple)):
            default = " ".join(str(x) for x in default)
        return f"{text} (default: {default})"
