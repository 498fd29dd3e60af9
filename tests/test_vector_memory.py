"""A vector env is sized against the memory the process can still allocate: one too large is
a clear error before any robot is built, never numpy's MemoryError or an abort."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from optional import require

gymnasium = require("gymnasium")
from idiorust import gym as igym  # noqa: E402
from idiorust.errors import ConfigError  # noqa: E402


def test_a_million_robots_are_refused_with_the_estimate() -> None:
    with pytest.raises(ConfigError, match=r"num_envs = 1048576: the vector env would need about"):
        igym.MazeVectorEnv(num_envs=1 << 20, maze="m1")


def test_under_an_address_space_cap_the_refusal_comes_first() -> None:
    # 100,000 robots need about 6.6 GiB: under a 4 GB cap that is refused, not attempted.
    script = textwrap.dedent(
        """
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (4_000_000_000, resource.RLIM_INFINITY))
        from idiorust import gym
        from idiorust.errors import ConfigError
        try:
            gym.MazeVectorEnv(num_envs=100_000, maze="m1")
        except ConfigError as exc:
            print("refused:", exc)
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300, check=False
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.startswith("refused: num_envs = 100000: the vector env would need"), (
        done.stdout + done.stderr[-2000:]
    )
