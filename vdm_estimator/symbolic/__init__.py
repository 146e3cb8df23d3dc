"""Symbolic (sympy) derivation of the VDMNav models: state dynamics, aerodynamics, observations.

Nothing here runs at import time; :mod:`vdm_estimator.codegen` drives the derivation and writes
``vdm_estimator/generated/``. Conventions: ``docs/conventions.md``.
"""
