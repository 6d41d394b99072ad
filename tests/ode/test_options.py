"""Integrator options: validated on construction."""

import pytest

from fmireach.errors import InputError
from fmireach.ode import IntegratorOptions


def test_options_are_checked():
    with pytest.raises(InputError, match="order_t"):
        IntegratorOptions(order_t=0)
    with pytest.raises(InputError, match="min_step"):
        IntegratorOptions(min_step=2.0, max_step=1.0)


def test_options_are_frozen():
    opt = IntegratorOptions()
    with pytest.raises(AttributeError):
        opt.order_t = 3
