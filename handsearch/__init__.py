"""handsearch: what can an object held in a robot hand's fingertips do?

Hervé-group analysis of hands (object DOF, motion composition, uncontrollable motion,
checked numerically on the finite manifold) and a design-space search over layouts.
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
