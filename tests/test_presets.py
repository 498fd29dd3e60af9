"""Named presets (``--preset``): the paper-fit point, taken whole by every command that takes
``--variant``, with the command line's own options over it."""

from __future__ import annotations

import pytest

from helpers import run_cli
from idiorust.cli.main import build_parser
from idiorust.errors import ConfigError
from idiorust.plan.plans import Params
from idiorust.plan.presets import PRESETS, preset_overrides
from idiorust.study.factors import FACTORS


def test_the_paper_fit_preset_is_a_point_of_the_factor_space() -> None:
    overrides = preset_overrides("paper-fit")
    params = Params().with_overrides(overrides)
    assert params.steering == "proportional" and params.memory == "off"
    names = {f.name for f in FACTORS} | {"laser_noise", "sonar_noise"}
    names |= {"pose_jitter_xy", "pose_jitter_theta"}
    assert set(overrides) <= names
    assert preset_overrides(None) == {}
    with pytest.raises(ConfigError, match="unknown preset"):
        preset_overrides("nope")


@pytest.mark.parametrize(
    "argv",
    [
        ["reproduce", "--out", "x"],
        ["experiment", "plan.toml"],
        ["study", "robustness"],
        ["sweep", "--system", "ID", "--b", "5,80", "--out", "x"],
        ["run", "--system", "ID", "--maze", "m1"],
    ],
)
def test_every_command_with_variants_takes_the_preset(argv: list[str]) -> None:
    args = build_parser().parse_args([*argv, "--preset", "paper-fit"])
    assert args.preset == "paper-fit"


def test_the_command_line_overrides_the_preset(capsys: pytest.CaptureFixture[str]) -> None:
    from idiorust.cli.common import fixed_params, variant_overrides

    got = fixed_params(["b=5"], ["ties=random"], preset="paper-fit")
    assert got["b"] == 5.0 and got["ties"] == "random"
    assert got["memory"] == PRESETS["paper-fit"].overrides["memory"]
    assert variant_overrides(["away=behind"], "paper-fit")["away"] == "behind"
    code, _, err = run_cli(["study", "robustness", "--preset", "bogus"], capsys)
    assert code != 0 and "--preset" in err
