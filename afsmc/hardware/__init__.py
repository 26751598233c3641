"""Real hardware around the ideal plant: an actuator's lag and rate limit, a sensor's delay and
quantisation, joint friction.
"""

__all__: list[str] = []
