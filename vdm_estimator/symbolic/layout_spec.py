"""State, error-state, input, parameter and noise layouts, declared once per platform.

full    = pos(3) vel(3) quat(4) omega(3) coef(n_c) act(n_a) wind(3) bias_f(3) bias_w(3)
          wind_mean(2) baro_bias(1)
reduced = the same without ``coef``; the coefficients move to the end of the parameter vector p.
Error state: ``quat`` (4) becomes ``att`` (3, body-frame rotation vector), ``pos`` is NED metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from vdm_estimator.symbolic.platforms import PlatformSpec

LAYOUTS = ("full", "reduced")
BASE_P = ("m", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz", "S", "b", "c", "D", "rho")
LEVER_P = ("r_bI_x", "r_bI_y", "r_bI_z", "r_bG_x", "r_bG_y", "r_bG_z")


def _sym(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


@dataclass(frozen=True)
class Block:
    """A named block: element names of the state and size in the error state."""

    name: str
    names: tuple[str, ...]
    error_name: str
    error_size: int


@dataclass(frozen=True)
class Layout:
    """Symbolic layout of one platform x variant (``full`` or ``reduced``)."""

    platform: PlatformSpec
    variant: str
    blocks: tuple[Block, ...]
    p_names: tuple[str, ...]
    noise_blocks: tuple[tuple[str, int], ...]

    @property
    def x_names(self) -> tuple[str, ...]:
        """State element names in order."""
        return tuple(n for b in self.blocks for n in b.names)

    @property
    def u_names(self) -> tuple[str, ...]:
        """Command names in order (``u_<command>``)."""
        return tuple(f"u_{c}" for c in self.platform.commands)

    def state_blocks(self) -> dict[str, tuple[int, int]]:
        """Block name -> (start, size) in the state vector."""
        return _offsets([(b.name, len(b.names)) for b in self.blocks])

    def error_blocks(self) -> dict[str, tuple[int, int]]:
        """Block name -> (start, size) in the error state."""
        return _offsets([(b.error_name, b.error_size) for b in self.blocks])

    def noise_offsets(self) -> dict[str, tuple[int, int]]:
        """Noise block name -> (start, size) in the process-noise vector w."""
        return _offsets(list(self.noise_blocks))

    @property
    def n_x(self) -> int:
        return sum(len(b.names) for b in self.blocks)

    @property
    def n_dx(self) -> int:
        return sum(b.error_size for b in self.blocks)

    @property
    def n_w(self) -> int:
        return sum(s for _, s in self.noise_blocks)

    def x_syms(self) -> list[sp.Symbol]:
        return [_sym(n) for n in self.x_names]

    def u_syms(self) -> list[sp.Symbol]:
        return [_sym(n) for n in self.u_names]

    def p_syms(self) -> list[sp.Symbol]:
        return [_sym(n) for n in self.p_names]


def _offsets(sizes: list[tuple[str, int]]) -> dict[str, tuple[int, int]]:
    out: dict[str, tuple[int, int]] = {}
    start = 0
    for name, size in sizes:
        out[name] = (start, size)
        start += size
    return out


def make_layout(platform: PlatformSpec, variant: str) -> Layout:
    """Layout of ``platform`` for ``variant`` in :data:`LAYOUTS`."""
    if variant not in LAYOUTS:
        raise ValueError(f"make_layout: unknown layout {variant!r}; known: {LAYOUTS}")
    full = variant == "full"
    blocks = [
        Block("pos", ("lat", "lon", "h"), "pos", 3),
        Block("vel", ("vN", "vE", "vD"), "vel", 3),
        Block("quat", ("q0", "q1", "q2", "q3"), "att", 3),
        Block("omega", ("wx", "wy", "wz"), "omega", 3),
    ]
    if full:
        blocks.append(Block("coef", platform.coefficients, "coef", len(platform.coefficients)))
    acts = tuple(f"a_{a}" for a in platform.actuators)
    blocks += [
        Block("act", acts, "act", len(acts)),
        Block("wind", ("wN", "wE", "wD"), "wind", 3),
        Block("bias_f", ("bfx", "bfy", "bfz"), "bias_f", 3),
        Block("bias_w", ("bwx", "bwy", "bwz"), "bias_w", 3),
        # slow mean horizontal wind (N, E) the gust wind decays to (random walk; the Gauss-Markov
        # coupling is the platform's, docs/estimator.md "Wind model")
        Block("wind_mean", ("wmN", "wmE"), "wind_mean", 2),
        # barometric height offset (random walk): baro = h + b_baro
        Block("baro_bias", ("bbaro",), "baro_bias", 1),
    ]
    act_p = tuple(f"{k}_{a}" for a in platform.actuators for k in ("tau", "gain", "offset"))
    p_names = BASE_P + act_p + LEVER_P + (() if full else platform.coefficients)
    noise: list[tuple[str, int]] = [("force", 3), ("ang_acc", 3), ("act", len(acts))]
    if full:
        noise.append(("coef", len(platform.coefficients)))
    noise += [("wind", 3), ("bias_f", 3), ("bias_w", 3), ("wind_mean", 2), ("baro_bias", 1)]
    return Layout(platform, variant, tuple(blocks), p_names, tuple(noise))
