"""``study mechanisms --mcap``: every logged run of the study (run now or read back from the
log dataset) also as one MCAP file in ``logs-mcap/``, the dataset's log on every column MCAP
carries; the option is checked before any run and refused by the sections that log nothing."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from fakes import FakeBackend
from idiorust.cli.main import main
from idiorust.engines.backend import NativeBackend
from idiorust.errors import ConfigError
from idiorust.plan.plans import Params
from idiorust.runs import logfile
from idiorust.runs.logstore import LogDataset
from idiorust.study import sections as study
from idiorust.study.options import StudyOptions
from optional import require

#: Short runs of two systems: the files, not the findings, are under test.
SHORT = Params(t_max=20.0)
SYSTEMS = {"systems": ("ID", "R8"), "baselines": ()}


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_a_resumed_study_writes_every_logged_run_as_mcap(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    require("mcap")
    from idiorust.runs.mcaplog import MCAP_COLUMNS

    backend = NativeBackend()
    options = StudyOptions(params=SHORT, threads=2, make_plots=False)
    first = study.mechanisms_study(backend, tmp_path, runs=2, options=options, **SYSTEMS)
    folder = first.directory / study.MCAP_LOGS
    assert first.executed == 4 and not folder.exists()
    assert "logs-mcap" not in (first.directory / "report.md").read_text()
    again = study.mechanisms_study(
        backend, tmp_path, runs=2, options=StudyOptions(params=SHORT, mcap=True), **SYSTEMS
    )
    assert again.executed == 0 and again.reused == 4  # every file from the dataset's logs
    assert "`logs-mcap/` (one MCAP file per run" in (again.directory / "report.md").read_text()
    assert again.meta["mcap_logs"] == str(folder)
    runs = list(LogDataset(again.directory / "logs").runs())
    names = {study.mcap_name(identity) for identity, _ in runs}
    assert len(names) == len(runs) == 4
    assert {p.name for p in folder.iterdir()} == names
    for identity, log in runs:
        columns, meta = logfile.read_log_identity(folder / study.mcap_name(identity))
        assert meta == {k: str(v) for k, v in identity.items()}
        assert set(columns) == {*MCAP_COLUMNS, "concentrations"}
        for name in MCAP_COLUMNS:
            got, want = columns[name], log[name]
            assert got is not None and want is not None and got.dtype == want.dtype, name
            if name == "theta":  # from the quaternion: within an ulp or two
                np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
            else:
                np.testing.assert_array_equal(got, want, err_msg=name)
        if identity["system"] == "ID":
            np.testing.assert_array_equal(columns["concentrations"], log["concentrations"])
        else:
            assert columns["concentrations"] is None and log["concentrations"] is None
    # one writer: the file of a run is the bytes its export from the dataset writes
    identity = runs[0][0]
    export = tmp_path / "export.mcap"
    argv = ["replay", str(again.directory / "logs"), "--key", str(identity["key"])]
    code, _, err = run(capsys, *argv, "--out", str(export))
    assert code == 0, err
    assert export.read_bytes() == (folder / study.mcap_name(identity)).read_bytes()


def test_mcap_names_are_safe_and_unique() -> None:
    identity = {"key": "k1", "system": "ID", "paratope": "D1", "replicate": 3}
    name = study.mcap_name(identity)
    assert name.startswith("ID_D1_r3_") and name.endswith(".mcap")
    assert study.mcap_name({**identity, "key": "k2"}) != name
    hostile = study.mcap_name({**identity, "system": "../../etc/passwd", "paratope": "a/b"})
    assert "/" not in hostile and not hostile.startswith(".")


def test_the_cli_writes_a_file_per_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    require("mcap")
    argv = ["study", "mechanisms", "--out", str(tmp_path), "--runs", "1", "--set", "t_max=20"]
    code, out, err = run(capsys, *argv, "--quiet", "--no-plots", "--mcap")
    assert code == 0, err
    assert "runs: 12 executed, 0 reused" in out
    files = list((tmp_path / "study" / "mechanisms" / "logs-mcap").glob("*.mcap"))
    assert len(files) == 12


def test_mcap_is_checked_before_any_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    for name in ("mcap", "mcap.writer"):
        monkeypatch.setitem(sys.modules, name, None)  # as if the package were not installed
    options = StudyOptions(params=SHORT, mcap=True)
    backend = FakeBackend()
    with pytest.raises(ConfigError, match=r"^study mechanisms --mcap: an MCAP log needs the mcap"):
        study.mechanisms_study(backend, tmp_path, runs=1, options=options, **SYSTEMS)
    assert not (tmp_path / "results.sqlite").exists() and not (tmp_path / "study").exists()
    code, out, err = run(capsys, "study", "mechanisms", "--out", str(tmp_path), "--mcap")
    assert code == 1 and out == "" and len(err.strip().splitlines()) == 1
    assert "pip install idiorust[mcap]" in err and not (tmp_path / "results.sqlite").exists()


def test_another_section_refuses_mcap(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    backend = FakeBackend()
    with pytest.raises(
        ConfigError,
        match=r"^study robustness: option\(s\) mcap do not apply \(only the mechanisms section",
    ):
        study.robustness_study(backend, tmp_path, options=StudyOptions(mcap=True))
    both = StudyOptions(paratopes=("D3",), mcap=True)
    with pytest.raises(ConfigError, match=r"paratopes do not apply .*; option\(s\) mcap do not"):
        study.robustness_study(backend, tmp_path, options=both)
    with pytest.raises(ConfigError, match=r"^study mazes: option\(s\) mcap do not apply"):
        study.mazes_study(backend, tmp_path, options=StudyOptions(mcap=True))
    with pytest.raises(ConfigError, match="mcap must be True or False"):
        StudyOptions(mcap=1)  # type: ignore[arg-type]
    assert not (tmp_path / "results.sqlite").exists()
    with pytest.raises(SystemExit) as exit_info:
        main(["study", "mu", "--out", str(tmp_path), "--mcap"])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "unrecognized arguments: --mcap" in err
