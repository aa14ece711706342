"""Shared fixtures: robots, paths and small URDF arms written for the tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import THESIS_CENTER, THESIS_START, TILTED_DOWN, arm_urdf
from joulepath.path import Circle, ConstantOrientation
from joulepath.robot import Robot
from joulepath.robots import irb1600


@pytest.fixture(scope="session")
def irb6() -> Robot:
    return irb1600()


@pytest.fixture(scope="session")
def irb3() -> Robot:
    return irb1600(simplified=True)


@pytest.fixture(scope="session")
def thesis_circle() -> Circle:
    return Circle(center=THESIS_CENTER, radius=0.15, start=THESIS_START)


@pytest.fixture(scope="session")
def tilted_circle() -> Circle:
    return Circle(center=THESIS_CENTER, radius=0.15, start=THESIS_START,
                  orientation=ConstantOrientation(TILTED_DOWN))


@pytest.fixture()
def write_urdf(tmp_path: Path):
    def _write(text: str, name: str = "arm.urdf") -> Path:
        p = tmp_path / name
        p.write_text(text)
        return p

    return _write


@pytest.fixture()
def urdf_arm(write_urdf) -> Robot:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Robot.from_urdf(write_urdf(arm_urdf()), tcp_frame="tool0")
