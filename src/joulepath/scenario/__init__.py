"""Scenario files: schema, loading, and running every method on them."""

from joulepath.scenario.load import Built, build, load_scenario, parse_scenario
from joulepath.scenario.runner import run_scenario
from joulepath.scenario.schema import Scenario

__all__ = ["Built", "Scenario", "build", "load_scenario", "parse_scenario", "run_scenario"]
