"""Design helpers: the paper's pi/2 cylindrical-lens mode converter."""

from modesim.design.converter import ModeConverter, design_converter

__all__ = ["ModeConverter", "design_converter"]
