"""The use-case layer: one function per command that the command line, the Python API and a
sweep case all call, so a limit or a check holds in every path; one result shape; shared
options that behave the same on every command."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from agile_wrist.cli import build_parser, main
from agile_wrist.cli.commands import COMMANDS
from agile_wrist.config import load_config, parse_config
from agile_wrist.config.yamlio import load_yaml
from agile_wrist.errors import ConfigError
from agile_wrist.usecases import (
    CommandResult,
    animate,
    torques,
    track,
    workspace,
)
from agile_wrist.usecases.sweep import run_case

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
STAICU = CONFIGS / "staicu_example.yaml"
REORIENT = CONFIGS / "reorient_example.yaml"


def _subparsers():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def _flags(parser) -> set[str]:
    return {s for a in parser._actions for s in a.option_strings}


def test_every_command_is_in_the_table_and_the_parser():
    assert set(_subparsers()) == {c.name for c in COMMANDS}


@pytest.mark.parametrize("cmd", COMMANDS, ids=lambda c: c.name)
def test_shared_options_are_the_same_on_every_command(cmd):
    """Every command that writes takes --out and -q/--quiet; every command that draws takes
    --no-plots; each option means the same wherever it stands."""
    parser = _subparsers()[cmd.name]
    flags = _flags(parser)
    if cmd.output is not None:
        assert {"--out", "-q", "--quiet"} <= flags
        out = next(a for a in parser._actions if "--out" in a.option_strings)
        assert out.required
        quiet = next(a for a in parser._actions if "-q" in a.option_strings)
        assert quiet.dest == "quiet" and quiet.nargs == 0 and quiet.default is False
    else:
        assert "--out" not in flags
    if cmd.plots:
        plots = next(a for a in parser._actions if "--no-plots" in a.option_strings)
        assert plots.dest == "no_plots" and plots.default is False
    help_text = parser.format_help()
    assert help_text.count("--no-plots") <= 2 and help_text.count("--quiet") <= 2


def test_q_is_accepted_where_the_readme_says_it_silences_progress(tmp_path, capsys):
    """`torques -q` and `report -q` were refused before the options were shared."""
    assert main(["torques", str(STAICU), "--out", str(tmp_path / "t"), "-q", "--no-plots"]) == 0
    assert (tmp_path / "t" / "torques.csv").exists()
    assert not (tmp_path / "t" / "torques.png").exists()
    code = main(["report", "-q", "--no-plots", str(STAICU), "--out", str(tmp_path / "r")])
    assert code in (0, 1) and (tmp_path / "r" / "report.json").exists()
    capsys.readouterr()


def test_export_takes_out_and_keeps_the_old_mjcf_spelling(tmp_path, capsys):
    a, b = tmp_path / "a.xml", tmp_path / "b.xml"
    assert main(["export", str(STAICU), "--out", str(a)]) == 0
    assert main(["export", str(STAICU), "--mjcf", str(b)]) == 0
    assert a.read_text() == b.read_text()
    assert main(["export", str(STAICU), "--out", str(tmp_path / "c.txt")]) == 2
    assert "--out" in capsys.readouterr().err


def test_the_map_size_cap_holds_in_the_python_api_too():
    config = load_config(STAICU)
    with pytest.raises(ConfigError, match="at most 200,000"):
        workspace.run(config, tilt_steps=1000, azimuth_steps=1000, roll_deg=(0.0,))


def test_the_frame_cap_holds_in_the_python_api_too(tmp_path):
    config = load_config(STAICU)
    with pytest.raises(ConfigError, match="frames"):
        animate.run(config, out=tmp_path / "a.gif", frames=10**6)


def test_track_refuses_an_objective_it_does_not_follow_in_the_python_api_too():
    config = load_config(REORIENT)
    with pytest.raises(ConfigError, match="min_tracking"):
        track.run(config)


def test_a_sweep_case_records_the_metrics_of_the_use_case():
    """A sweep case is "run the use case, record its metrics": the row holds the same numbers
    the Python API returns."""
    base = load_yaml(STAICU)
    row = run_case(0, {}, base, str(STAICU), "torques")
    direct = torques.run(parse_config(base, source=STAICU, require_motion=True)).metrics()
    assert row["status"] == "ok"
    assert set(direct) <= set(row)
    for key, value in direct.items():
        assert row[key] == pytest.approx(float(value), rel=1e-12), key


def test_results_are_frozen_and_built_by_keyword():
    result = torques.run(load_config(STAICU, require_motion=True))
    assert isinstance(result, CommandResult)
    assert result.exit_code == 0 and result.ok and result.status == "ok"
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.status = "infeasible"
    with pytest.raises(TypeError):
        torques.TorquesResult("x", "ok")  # positional arguments are refused
    with pytest.raises(ValueError, match="status"):
        dataclasses.replace(result, status="fine")
    assert set(result.tables()) == {"torques.csv"}


def test_the_workspace_summary_counts_the_poses_below_the_configs_own_margin():
    """0 serial and 0 parallel singular poses can still break limits.min_conditioning: the
    summary and the metrics say how many, by the same measure as the report (the smaller of
    the inverse condition number and the serial measure)."""
    from agile_wrist.config import load_config
    from agile_wrist.render import summary
    from agile_wrist.usecases import workspace

    config = load_config("configs/reorient_example.yaml")
    result = workspace.run(config, tilt_steps=6, azimuth_steps=12)
    ws = result.map
    below = ws.reachable & (np.minimum(ws.conditioning, ws.serial) < 0.05)
    assert config.limits.min_conditioning == 0.05 and below.sum() > 0
    assert np.array_equal(result.below_margin(), below)
    assert result.metrics()["below_margin_share"] == pytest.approx(below.mean())
    text = summary(result)
    assert f"{int(below.sum())} of {int(ws.reachable.sum())} reachable below" in text
    assert "limits.min_conditioning 0.05" in text
