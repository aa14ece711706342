"""Built-in robots."""

from joulepath.robots.irb1600 import irb1600

__all__ = ["irb1600"]
