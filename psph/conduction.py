"""Heat conduction as a rate: ``dT/dt = alpha lap(T)`` (seed eq. 1, no sources)."""

from __future__ import annotations


class Conduction:
    """The conduction rate over an assembled Laplacian, with the halo refresh."""

    def __init__(self, operator, halo, alpha: float):
        self.operator = operator
        self.halo = halo
        self.alpha = float(alpha)
        self.evaluations = 0

    def __call__(self, field, t, out):
        self.halo.update(field)
        self.operator.apply(field, out, self.alpha)
        self.evaluations += 1
