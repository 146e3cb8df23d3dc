"""A conventional (GiiNav-like) hand-over state for the initialiser and filter tests."""

import math

import numpy as np

from shared.rotations import quat_from_euler


class Nav:
    def __init__(self) -> None:
        self.t_ns = 0
        self.lla = np.array([math.radians(46.5), math.radians(6.6), 500.0])
        self.v_n = np.array([20.0, 10.0, -1.0])
        self.q_nb = quat_from_euler(0.1, 0.05, 0.4)
        self.bias_f = np.array([0.01, 0.02, -0.03])
        self.bias_w = np.array([1e-4, 0.0, -1e-4])
        A = np.random.default_rng(0).normal(size=(15, 15))
        self.covariance = A @ A.T * 1e-3 + np.eye(15) * 1e-4
        self.wind_n: np.ndarray | None = None
        self.wind_cov: np.ndarray | None = None
