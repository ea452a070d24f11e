"""Every command line the README shows is one the tool takes: each synopsis parses with its
placeholders filled in, every config it names exists, and each example a reader can copy
runs to its documented exit code into a scratch folder."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from agile_wrist.cli import main
from agile_wrist.cli.main import build_parser

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")

# what a synopsis's placeholders stand for, to check that the words parse
PLACEHOLDERS = {
    "CONFIG": "configs/staicu_example.yaml",
    "SWEEP.yaml": "configs/sweep_example.yaml",
    "DIR": "OUT",
    "FILE": "OUT.gif",
    "FILE.xml": "OUT.xml",
    "CSV": "configs/excitation_motion.csv",
    "LOG.csv": "configs/excitation_motion.csv",
    "HELD_OUT.csv": "configs/excitation_held_out.csv",
    "ADDRESS": "tcp://127.0.0.1:8786",
    "N": "2",
    "A": "0",
    "B": "0",
    "C": "0",
    "A1": "0",
    "A2": "0",
    "A3": "0",
}
# the examples run whole here; sweep (a cold C build per robot) and identify (its logs are
# the loop's own outputs) run in their own tests
RUN = ("torques", "optimize", "report", "simulate", "track")
# the exit code the README gives an example: the report's motor C fails its continuous rating
EXIT = {"configs/staicu_report.yaml": 1}


def _command_lines() -> list[str]:
    """`agile-wrist ...` in backticks, and in code blocks (after `&&` where one installs)."""
    found = [re.sub(r"\s+", " ", m) for m in re.findall(r"`(agile-wrist [^`]*)`", README)]
    for block in re.findall(r"```(?:sh|bash)?\n(.*?)```", README, flags=re.S):
        for line in block.splitlines():
            if "agile-wrist " in line:
                found.append("agile-wrist " + line.split("agile-wrist ", 1)[1].strip())
    return sorted(set(found))


def _words(line: str) -> list[str] | None:
    """The words after `agile-wrist`, placeholders filled and optional groups dropped; None
    for a line that only names a command ("agile-wrist fk") or elides ("...")."""
    if "..." in line:
        return None
    line = re.sub(r"\[[^\]]*\]", "", line.replace("\\|", "|"))
    words = shlex.split(line)[1:]
    if ">" in words:  # a shell's redirection of what it prints
        words = words[: words.index(">")]
    if len(words) < 2:
        return None
    return [PLACEHOLDERS.get(w, w) for w in words]


LINES = _command_lines()


def test_the_readme_shows_every_command():
    shown = {line.split()[1] for line in LINES}
    subcommands = set(build_parser()._subparsers._group_actions[0].choices)
    assert subcommands <= shown, f"not in the README: {sorted(subcommands - shown)}"


@pytest.mark.parametrize("line", LINES)
def test_each_readme_command_line_parses_and_names_files_that_exist(line):
    words = _words(line)
    if words is None:
        assert line.split()[1] in build_parser()._subparsers._group_actions[0].choices
        return
    args = build_parser().parse_args(words)
    assert args.command.name == words[0]
    for word in words:
        if word.startswith("configs/"):
            assert (ROOT / word).is_file(), f"{line}: {word} does not exist"


EXAMPLES = [
    line for line in LINES if "configs/" in line and (words := _words(line)) and words[0] in RUN
]


def test_the_examples_are_found():
    assert {line.split()[1] for line in EXAMPLES} == set(RUN)


@pytest.mark.parametrize("line", EXAMPLES)
def test_each_readme_example_runs(line, tmp_path, monkeypatch, capsys):
    """As copied, but into a scratch folder (the committed results stay as they are)."""
    monkeypatch.chdir(ROOT)
    words = _words(line)
    at = words.index("--out") + 1
    words[at] = str(tmp_path / Path(words[at]).name)
    expected = next((code for name, code in EXIT.items() if name in words), 0)
    assert main(words) == expected, capsys.readouterr().err
    assert any((tmp_path / Path(words[at]).name).iterdir())
