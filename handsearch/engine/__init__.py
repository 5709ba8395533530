"""Layer 3, the numeric engine (the judge): generic figures on the closure manifold, finite
membership, re-posing, the claim check, and the independent Pinocchio cross-check.  May
import the layers below (core, model, algebra).
"""
