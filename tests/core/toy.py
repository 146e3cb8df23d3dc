"""A small linear toy platform and sensors with the core's protocols (no generated code).

State x = [p, v, b] (position m, velocity m/s, sensor bias m/s); command u = [a] (m/s^2).
p' = v, v' = a, b' = 0. Noise w = [accel noise, bias random walk].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vdm_estimator.core.model import Arr, PlatformModel


class ToyPlatform:
    name: str = "toy"
    reduced: bool = False
    n_x: int = 3
    n_dx: int = 3
    n_w: int = 2
    n_u: int = 1
    quat: slice | None = None

    def __init__(self, q_acc: float = 0.01, q_bias: float = 1e-4) -> None:
        self.p = np.zeros(0)
        self.qc = np.array([q_acc, q_bias])

    def f(self, x: Arr, u: Arr, out: Arr) -> None:
        out[0] = x[1]
        out[1] = u[0]
        out[2] = 0.0

    def F(self, x: Arr, u: Arr, out: Arr) -> None:
        out[:] = 0.0
        out[0, 1] = 1.0

    def G(self, x: Arr, u: Arr, out: Arr) -> None:
        out[:] = 0.0
        out[1, 0] = 1.0
        out[2, 1] = 1.0

    def model_commands(self, u: Arr) -> Arr:
        return u

    def retract(self, x: Arr, dx: Arr, out: Arr) -> None:
        np.add(x, dx, out=out)

    def local(self, x: Arr, x_ref: Arr) -> Arr:
        return np.asarray(x - x_ref)


class ToyReduced(ToyPlatform):
    """The toy with the bias frozen into p: x = [p, v]."""

    reduced: bool = True
    n_x: int = 2
    n_dx: int = 2
    n_w: int = 1

    def __init__(self, bias: float) -> None:  # noqa: D107
        self.p = np.array([bias])
        self.qc = np.array([0.01])

    def f(self, x: Arr, u: Arr, out: Arr) -> None:
        out[0] = x[1]
        out[1] = u[0]

    def F(self, x: Arr, u: Arr, out: Arr) -> None:
        out[:] = 0.0
        out[0, 1] = 1.0

    def G(self, x: Arr, u: Arr, out: Arr) -> None:
        out[:] = 0.0
        out[1, 0] = 1.0


class ToyPos:
    """Position sensor z = p."""

    name = "pos"
    dim = 1
    gate = 20.0

    def bind(self, platform: PlatformModel) -> None:
        self.platform = platform

    def measurement(self, msg: Any) -> tuple[Arr, Arr]:
        return np.array([float(msg)]), np.array([[0.25]])

    def observe(self, x: Arr, u: Arr, z: Arr, y_out: Arr, H_out: Arr) -> None:
        H_out[:] = 0.0
        H_out[0, 0] = 1.0
        y_out[0] = z[0] - x[0]


class ToyVel:
    """Biased velocity sensor z = v + b (b from the state, or from p when reduced)."""

    name = "vel"
    dim = 1
    gate = 20.0

    def bind(self, platform: PlatformModel) -> None:
        self.platform = platform

    def measurement(self, msg: Any) -> tuple[Arr, Arr]:
        return np.array([float(msg)]), np.array([[0.01]])

    def observe(self, x: Arr, u: Arr, z: Arr, y_out: Arr, H_out: Arr) -> None:
        H_out[:] = 0.0
        H_out[0, 1] = 1.0
        if self.platform.reduced:
            b = float(self.platform.p[0])
        else:
            H_out[0, 2] = 1.0
            b = float(x[2])
        y_out[0] = z[0] - x[1] - b


def reduce_toy(x: Arr, P: Arr) -> tuple[Arr, Arr]:
    """Full toy state -> reduced (drop the bias)."""
    return x[:2].copy(), P[:2, :2].copy()
