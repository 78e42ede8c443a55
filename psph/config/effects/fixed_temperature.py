"""``[effects.fixed_temperature]``: faces held at a fixed temperature
(the model: :mod:`psph.physics.effects.fixed_temperature`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from psph import require
from psph.config.effects.schemas import schema


HELD_AT = ("particles", "geometry")


@schema("fixed_temperature", order=40)
@dataclass(frozen=True)
class FixedTemperatureParams:
    """``[effects.fixed_temperature]``: K; 0 leaves that face free."""

    top: float = 0.0  # the face z = lz
    bottom: float = 0.0  # the face z = 0
    surface: float = 0.0  # the whole surface (every face of the box, or of a part)
    layers: int = 1  # lattice layers held at each named face
    profile: tuple = ()  # ((z, T), ...): the held particles take T(z) (m, K)
    # "particles": the surface's particles are held; "geometry": a sphere's surface at its
    # radius, by odd images through the tangent plane (no particle held)
    held_at: str = "particles"

    def __post_init__(self):
        s = "effects.fixed_temperature"
        require.non_negative(s, self, "top", "bottom", "surface")
        require.choice(s, "held_at", self.held_at, HELD_AT)
        if self.held_at == "geometry" and not self.surface:
            raise ValueError(f"{s}.held_at = 'geometry' holds a part's surface: give surface (K)")
        if not (self.top or self.bottom or self.surface):
            raise ValueError("effects.fixed_temperature: give top, bottom or surface (K)")
        if self.surface and (self.top or self.bottom):
            raise ValueError(f"{s}.surface holds every face, top and bottom included: give "
                             f"surface alone, or top and bottom")
        if not (isinstance(self.layers, int) and not isinstance(self.layers, bool)
                and self.layers >= 1):
            raise ValueError(f"{s}.layers = {self.layers!r} must be a whole number of at least 1")
        if self.profile:
            try:
                points = tuple((float(z), float(t)) for z, t in self.profile)
            except (TypeError, ValueError):
                raise ValueError(f"{s}.profile = {self.profile!r} must be a list of [z, T] "
                                 f"pairs") from None
            zs = [z for z, _ in points]
            if (len(points) < 2 or any(b <= a for a, b in zip(zs, zs[1:]))
                    or not all(map(math.isfinite, zs))
                    or not all(math.isfinite(t) and t > 0 for _, t in points)):
                raise ValueError(f"{s}.profile needs at least two [z, T] points, z increasing, "
                                 f"T finite and above 0 K")
            object.__setattr__(self, "profile", points)

    def check_scene(self, config) -> None:
        if config.domain.is_solid and (self.top or self.bottom):
            raise ValueError("effects.fixed_temperature.top and .bottom hold the box's faces; "
                             "a part (domain.mesh or domain.parts) has none: use surface")
        if self.held_at == "geometry":
            parts = config.domain.parts
            if (len(parts) != 1 or parts[0].shape != "sphere" or config.domain.rotate
                    or config.domain.translate):
                raise ValueError("effects.fixed_temperature.held_at = 'geometry' needs a part "
                                 "that is one sphere ([[domain.parts]], not rotated or moved); "
                                 "use held_at = 'particles'")
            if (config.numerics.surface_scheme != "PSE"
                    or config.numerics.truncated_rows != "surface_scheme"):
                raise ValueError("effects.fixed_temperature.held_at = 'geometry' needs "
                                 "numerics.surface_scheme = 'PSE' and truncated_rows = "
                                 "'surface_scheme' (the rows that see the images are the "
                                 "rows the surface cuts)")
