"""Regenerate every result committed under results/ from the bundled configs.

    python scripts/regenerate_results.py            # into results/
    python scripts/regenerate_results.py --out DIR  # elsewhere, e.g. to compare with results/

Each entry is the command line a user would type; a change that alters any committed file
(other than the timings and iteration counts in solution.json) changes behaviour.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
from pathlib import Path

from agile_wrist.cli import main
from agile_wrist.publish import atomic_write_text

ROOT = Path(__file__).resolve().parent.parent


def runs(out: Path) -> list[list[str]]:
    cfg = Path("configs")  # relative, as a user types it: the JSON files record the path
    reorient = out / "reorient_example"
    ident = out / "identify_example"
    return [
        ["torques", str(cfg / "staicu_example.yaml"), "--out", str(out / "staicu_example")],
        ["optimize", "-q", str(cfg / "reorient_example.yaml"), "--out", str(reorient)],
        [
            "animate",
            str(cfg / "reorient_example.yaml"),
            "--trajectory",
            str(reorient / "trajectory.csv"),
            "--out",
            str(reorient / "wrist.gif"),
        ],
        ["report", str(cfg / "staicu_report.yaml"), "--out", str(out / "staicu_report")],
        ["workspace", str(cfg / "reorient_example.yaml"), "--out", str(out / "workspace_example")],
        ["codegen", str(cfg / "staicu_example.yaml"), "--out", str(out / "codegen_example")],
        [
            "simulate",
            "-q",
            str(cfg / "simulate_example.yaml"),
            "--out",
            str(out / "simulate_example"),
        ],
        ["sweep", "-q", str(cfg / "sweep_example.yaml"), "--out", str(out / "sweep_example")],
        ["track", "-q", str(cfg / "track_example.yaml"), "--out", str(out / "track_example")],
        [
            "export",
            str(cfg / "simulate_example.yaml"),
            "--mjcf",
            str(out / "simulate_example" / "wrist.xml"),
        ],
        # the identification loop: the excitation designed for the config's robot and motors,
        # a log along it and a held-out log of the robot as built, the estimate, the report on
        # it and on the plant's truth
        [
            "optimize",
            "-q",
            str(cfg / "identify_example.yaml"),
            "--out",
            str(ident / "excitation"),
        ],
        *[
            [
                "simulate",
                "-q",
                "--no-plots",
                str(cfg / "identify_example.yaml"),
                "--trajectory",
                str(motion),
                "--out",
                str(ident / folder),
            ]
            for motion, folder in (
                (ident / "excitation" / "trajectory.csv", "log"),
                (cfg / "excitation_held_out.csv", "held_out"),
            )
        ],
        [
            "identify",
            "-q",
            str(cfg / "identify_example.yaml"),
            "--log",
            str(ident / "log" / "simulation.csv"),
            "--validate",
            str(ident / "held_out" / "simulation.csv"),
            "--out",
            str(ident / "identified"),
        ],
        *[
            [
                "report",
                str(config),
                "--trajectory",
                str(ident / "excitation" / "trajectory.csv"),
                "--out",
                str(ident / folder),
            ]
            for config, folder in (
                (ident / "identified" / "identified.yaml", "report"),
                (cfg / "identify_truth.yaml", "report_truth"),
            )
        ],
    ]


# commands whose result is what they print: (argv, the file their output goes to, as a shell's
# `agile-wrist ... > FILE` would write it)
def printed(out: Path) -> list[tuple[list[str], Path]]:
    fk = ["fk", "configs/staicu_example.yaml", "--motors-deg", "10", "-5", "20", "--json"]
    return [(fk, out / "fk_example" / "fk.json")]


def regenerate(out: Path) -> int:
    out = out.absolute()
    os.chdir(ROOT)
    if out.is_relative_to(ROOT):  # paths recorded in the results stay the checkout's own
        out = out.relative_to(ROOT)
    (out / "sweep_example" / "sweep.db").unlink(missing_ok=True)  # a sweep starts afresh
    for argv in runs(out):
        print("+ agile-wrist " + " ".join(argv), file=sys.stderr, flush=True)
        code = main(argv)
        if code not in (0, 1):  # the report example is meant to say "not feasible" (exit 1)
            return code
    for argv, path in printed(out):
        print("+ agile-wrist " + " ".join(argv) + f" > {path}", file=sys.stderr, flush=True)
        text = io.StringIO()
        with contextlib.redirect_stdout(text):
            code = main(argv)
        if code:
            return code
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, text.getvalue())
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "results", help="target folder")
    sys.exit(regenerate(parser.parse_args().out))
