"""Options of the validated Taylor-model integrator."""

from __future__ import annotations

from dataclasses import dataclass

from fmireach.errors import InputError

#: The ranges of the orders, shared with the problem file's ``[analysis]`` keys that set them.
ORDER_T_RANGE = (1, 30)
ORDER_Q_RANGE = (1, 20)


@dataclass(frozen=True)
class IntegratorOptions:
    """Settings (frozen, documented defaults) of :func:`fmireach.ode.integrate` and :func:`fmireach.ode.reach_ode`.

    The method is Makino & Berz's Taylor-model integrator ("Taylor models and
    other validated functional inclusion methods", 2003) in the form of
    TaylorModels.jl's ``validated_integ`` (Benet, Forets, Sanders, Schilling,
    2019): jet transport of the initial Taylor model to ``order_t`` in time
    with coefficients truncated at ``order_q`` in the domain variables, the
    step proved by a Picard-operator inclusion (Corliss & Rihm, 1996;
    Nedialkov, Jackson & Corliss, 1999, Theorem 3.1). Remainder control for
    long horizons: the remainder is carried in linear remainder coordinates
    re-framed by QR every step (Lohner, 1988), and the returned Taylor models
    are shrink wrapped (Berz & Makino, 2005; Bünger, 2018).

    Fields, with defaults:

    - ``order_t = 8``: degree of the Taylor polynomial in time; the Lagrange
      remainder uses the coefficient of order ``order_t + 1``.
    - ``order_q = 6``: total degree of the coefficients in the domain variables.
    - ``abs_tol = 1e-9``: target size of the last Taylor term on a step; the
      step is ``0.9 * min_i (abs_tol / |x_i,k|) ** (1 / k)`` over ``k = order_t - 1, order_t``.
      A switching step of a piecewise field (first order, across a switching
      surface) keeps ``h`` times the width of its relaxed derivative within
      ``max(abs_tol, 0.1 * the state's width)`` instead (``fmireach.ode.integrator``).
    - ``fixed_step = None``: a step to take instead of the adaptive one (still
      halved when it cannot be validated).
    - ``max_step = 1.0``, ``min_step = 1e-8``: bounds of the step; a step that cannot be
      validated at ``min_step`` ends the flowpipe with status "unknown".
    - ``picard_tries = 8``: inflations of the a-priori enclosure before the step is halved.
    - ``inflation = 0.05``: relative growth of the enclosure per inflation
      (plus ``1e-12`` absolute, so that a point enclosure can grow).
    - ``shrink_wrap = True``: absorb the remainder of the returned Taylor
      models (``Flowpipe.final``) into their polynomial when that is proved
      possible; this reparametrises the domain variables.
    - ``keep_coordinates = False``: return ``Flowpipe.final`` with its
      remainder coordinates (``extra`` linear variables, one per variable of the
      field) instead of bounding them and shrink wrapping; a closed loop hands
      them to the next period's integration, which continues them, so the
      remainder keeps its dependencies across periods instead of being boxed.
    - ``max_steps = 1_000_000``: a guard against runaway step counts.
    """

    order_t: int = 8
    order_q: int = 6
    abs_tol: float = 1e-9
    fixed_step: float | None = None
    max_step: float = 1.0
    min_step: float = 1e-8
    picard_tries: int = 8
    inflation: float = 0.05
    shrink_wrap: bool = True
    keep_coordinates: bool = False
    max_steps: int = 1_000_000

    def __post_init__(self):
        checks = (
            ("order_t", isinstance(self.order_t, int) and ORDER_T_RANGE[0] <= self.order_t <= ORDER_T_RANGE[1],
             "an integer in {}..{}".format(*ORDER_T_RANGE)),
            ("order_q", isinstance(self.order_q, int) and ORDER_Q_RANGE[0] <= self.order_q <= ORDER_Q_RANGE[1],
             "an integer in {}..{}".format(*ORDER_Q_RANGE)),
            ("abs_tol", self.abs_tol > 0, "a positive number"),
            ("fixed_step", self.fixed_step is None or self.fixed_step > 0, "a positive number or None"),
            ("max_step", self.max_step > 0, "a positive number"),
            ("min_step", 0 < self.min_step <= self.max_step, "a positive number not above max_step"),
            ("picard_tries", isinstance(self.picard_tries, int) and self.picard_tries >= 1, "a positive integer"),
            ("inflation", self.inflation > 0, "a positive number"),
            ("max_steps", isinstance(self.max_steps, int) and self.max_steps >= 1, "a positive integer"),
        )
        for name, ok, expected in checks:
            if not ok:
                exc = InputError(f"integrator option {name} = {getattr(self, name)!r}: expected {expected}")
                exc.option, exc.expected = name, expected  # a file's reader names its own key with them
                raise exc
