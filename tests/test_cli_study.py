"""``idiorust study`` and ``reproduce --robustness`` on the real simulator (small sizes)."""

from __future__ import annotations

import dataclasses
import inspect
from pathlib import Path

import pytest

from fakes import FakeBackend
from idiorust.cli.main import build_parser, main
from idiorust.cli.study import options_from_args, section_values
from idiorust.study import SECTION_OPTIONS, SECTIONS, STUDY_SECTIONS, StudyOptions


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_study_mechanisms_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(
        capsys,
        "study",
        "mechanisms",
        "--out",
        str(tmp_path),
        "--runs",
        "2",
        "--quiet",
        "--no-plots",
        "--threads",
        "2",
    )
    assert code == 0
    assert f"report: {tmp_path / 'study' / 'mechanisms' / 'report.md'}" in out
    assert "runs: 24 executed, 0 reused" in out
    code, out, _ = run(
        capsys,
        "study",
        "mechanisms",
        "--out",
        str(tmp_path),
        "--runs",
        "2",
        "--quiet",
        "--no-plots",
    )
    assert code == 0 and "runs: 0 executed, 24 reused" in out


def test_study_mazes_cli_needs_a_maze(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "study", "mazes", "--out", str(tmp_path), "--no-family")
    assert code == 2 and "--no-family needs at least one --maze" in err
    code, _, err = run(
        capsys, "study", "mazes", "--out", str(tmp_path), "--no-family", "--maze", "nowhere.toml"
    )
    assert code == 1 and "nowhere.toml" in err
    code, out, _ = run(
        capsys,
        "study",
        "mazes",
        "--out",
        str(tmp_path),
        "--no-family",
        "--maze",
        "m2",
        "--runs",
        "2",
        "--quiet",
        "--no-plots",
        "--resamples",
        "50",
    )
    assert code == 0
    assert "claim id_vs_r8 (pooled):" in out


def test_reproduce_cites_the_robustness_study(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(tmp_path)
    code, printed, _ = run(
        capsys,
        "study",
        "robustness",
        "--out",
        out,
        "--blocks",
        "2",
        "--size",
        "2",
        "--quiet",
        "--no-plots",
        "--resamples",
        "50",
        "--systems",
        "paper",
    )
    assert code == 0 and "finding 5 (M2):" in printed
    code, printed, err = run(
        capsys, "reproduce", "--out", out, "--runs", "2", "--no-plots", "--quiet"
    )
    assert code == 0, err
    report = (tmp_path / "report.md").read_text()
    assert "Robustness (2 blocks x 2)" in report
    # block 0 of the study is the protocol at its size: nothing runs again
    assert "(0 executed," in printed
    # runs of another parameter set are not what the study measured: not cited
    code, _, err = run(
        capsys, "reproduce", "--out", out, "--runs", "2", "--no-plots", "--quiet", "--exact"
    )
    assert code == 0
    assert "not citing" in err and "parameters" in err
    assert "Robustness (2 blocks" not in (tmp_path / "report.md").read_text()
    code, _, err = run(
        capsys,
        "reproduce",
        "--out",
        out,
        "--runs",
        "2",
        "--no-plots",
        "--quiet",
        "--robustness",
        str(tmp_path / "missing.csv"),
    )
    assert code == 1 and "missing.csv" in err


def test_study_mu_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(
        capsys,
        "study",
        "mu",
        "--out",
        str(tmp_path),
        "--systems",
        "R8",
        "--mu-stall",
        "0,50",
        "--runs",
        "2",
        "--quiet",
        "--no-plots",
        "--resamples",
        "50",
        "--threads",
        "2",
    )
    assert code == 0, err
    assert f"report: {tmp_path / 'study' / 'mu' / 'report.md'}" in out
    assert "optimum R8: mu_stall " in out
    with pytest.raises(SystemExit) as exit_info:
        main(["study", "mu", "--out", str(tmp_path), "--free", "loose"])
    assert exit_info.value.code == 2 and "--free" in capsys.readouterr().err


def test_the_registry_has_every_section() -> None:
    assert tuple(STUDY_SECTIONS) == SECTIONS == tuple(SECTION_OPTIONS)
    assert {s.name for s in STUDY_SECTIONS.values()} == set(SECTIONS)


@pytest.mark.parametrize("name", SECTIONS)
def test_each_study_default_is_the_library_s(name: str) -> None:
    """``idiorust study NAME`` with no option passes its function exactly the function's own
    defaults, and the options the section reads at StudyOptions' defaults."""
    section = STUDY_SECTIONS[name]
    args = build_parser().parse_args(["study", name])
    keywords = section.keywords(section_values(args, section))
    signature = inspect.signature(section.function).parameters
    assert keywords, name
    for keyword, value in keywords.items():
        assert value == signature[keyword].default, f"study {name} --{keyword}"
    options = options_from_args(args)
    defaults = {f.name: f.default for f in dataclasses.fields(StudyOptions)}
    for option in section.reads:
        assert getattr(options, option) == defaults[option], f"study {name}: {option}"
    assert options.params is None and options.threads is None


def test_the_help_shows_each_default(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["study", "mu", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(0:100:5)" in text and "(R7,R8,R9)" in text and "(48)" in text
    assert "bootstrap resamples (1999)" in text and "(D1,D2)" in text
    with pytest.raises(SystemExit):
        main(["study", "rm", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(0,0.5,1,2,4,8)" in text and "(0:100:10)" in text


def test_an_option_a_section_does_not_read_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # the command line offers only what a section reads ...
    with pytest.raises(SystemExit):
        argv = ["study", "robustness", "--out", str(tmp_path), "--paratopes", "D3"]
        main([*argv, "--blocks", "1", "--size", "1", "--quiet"], backend=FakeBackend())
    assert "--paratopes" in capsys.readouterr().err
    # ... and the library refuses the rest before anything runs
    code, _, err = run(capsys, "study", "sensitivity", "--out", str(tmp_path), "--paratopes", "")
    assert code == 1 and "paratopes" in err
