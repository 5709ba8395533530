"""Layer 4, analysis of one hand: the graph of kinematic constraints and its serial and
parallel reductions, :func:`~handsearch.analysis.analyze.analyze` and actuator sets.  May
import the layers below (core … engine).
"""
