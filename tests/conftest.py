"""Shared fixtures: robots, paths and small URDF arms written for the tests."""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from helpers import THESIS_CENTER, THESIS_START, TILTED_DOWN, arm_urdf
from joulepath.joint_path import JointPath
from joulepath.path import Circle, ConstantOrientation
from joulepath.robot import Robot
from joulepath.robots import irb1600
from joulepath.run import RunResult, example_result


@pytest.fixture(scope="session")
def irb6() -> Robot:
    return irb1600()


@pytest.fixture(scope="session")
def irb6_tool(irb6: Robot) -> Robot:
    """The IRB 1600 with the thesis circle's 100 mm tool along the flange's z axis."""
    tool = np.eye(4)
    tool[2, 3] = 0.1
    return irb6.with_tool(tool)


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


@pytest.fixture(scope="session")
def thesis_joint_path(irb3: Robot, thesis_circle: Circle) -> Callable[[int], JointPath]:
    """The thesis circle on the 3-DOF IRB 1600 with n grid points, built once per n.

    The joint paths are shared by every test of the session: do not modify them.
    """
    @functools.cache
    def build(n: int) -> JointPath:
        return JointPath.from_cartesian(irb3, thesis_circle, n)

    return build


@pytest.fixture(scope="session")
def tilted_joint_path(irb6: Robot, tilted_circle: Circle) -> Callable[[int], JointPath]:
    """The tilted-tool thesis circle on the 6-DOF IRB 1600 with n grid points, built once per n."""
    @functools.cache
    def build(n: int) -> JointPath:
        return JointPath.from_cartesian(irb6, tilted_circle, n)

    return build


@pytest.fixture(scope="session")
def example_run() -> RunResult:
    """``example_result(n=100)``, shared read-only (tests that modify it build their own)."""
    return example_result(n=100)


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
