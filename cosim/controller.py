"""The vehicle speed controller of the paper (Table 7, Figure 14)."""
from __future__ import annotations


class PID:
    """Discrete PID, run once per macro step h: error (km/h) -> throttle (%).

    u = kp e + ki I + kd de/dt, saturated to [low, high].  Anti-windup by conditional
    integration: the integral I (forward Euler, in km/h s) does not grow while the output is
    saturated and the error pushes it further into saturation, so the controller leaves
    saturation as soon as the error changes sign.  The derivative acts on the error's
    backward difference (kd = 0 in Table 7)."""

    def __init__(self, kp: float, ki: float, kd: float, h: float, low: float = 0.0,
                 high: float = 100.0):
        if not h > 0:
            raise ValueError(f"PID sample time must be positive (got {h})")
        if not low < high:
            raise ValueError(f"PID limits must satisfy low < high (got {low}, {high})")
        self.kp, self.ki, self.kd, self.h, self.low, self.high = kp, ki, kd, h, low, high
        self.integral = 0.0
        self.previous_error = None

    def _terms(self, error):
        derivative = 0.0 if self.previous_error is None else (error - self.previous_error) / self.h
        return self.kp * error + self.kd * derivative

    def _clamp(self, u):
        return min(max(u, self.low), self.high)

    def output(self, error: float) -> float:
        """The output for this error without advancing the controller's state."""
        return self._clamp(self._terms(error) + self.ki * self.integral)

    def update(self, error: float) -> float:
        """Advances one sample with this error; returns the saturated output."""
        base = self._terms(error)
        candidate = self.integral + error * self.h
        u = base + self.ki * candidate
        winding_up = (u > self.high and error > 0) or (u < self.low and error < 0)
        if not winding_up:
            self.integral = candidate
        self.previous_error = error
        return self._clamp(base + self.ki * self.integral)
