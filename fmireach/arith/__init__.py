"""Rigorous arithmetic: outward rounding, intervals, polynomials and Taylor models."""

from fmireach.arith.interval import Interval

__all__ = ["Interval"]
