"""Rigorous arithmetic: outward rounding, intervals, polynomials and Taylor models."""

from fmireach.arith.interval import Interval
from fmireach.arith.taylor_model import TaylorModel

__all__ = ["Interval", "TaylorModel"]
