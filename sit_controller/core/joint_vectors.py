"""Tests and running extremes of one joint vector, compiled (core.jit.kernel): a numpy reduction on 7
numbers costs ~5 us here whatever it computes. The bridge's forwarder and plant call them on every
tick before its state can leave (docs/realtime.md)."""
from sit_controller.core.jit import kernel


@kernel
def all_finite(values):
    """True iff no value of the 1-D array is NaN or +-inf."""
    for i in range(values.shape[0]):
        if not abs(values[i]) < float('inf'):
            return False
    return True


@kernel
def extend_envelope(position, velocity, position_start, position_min, position_max, speed_max):
    """In place: position_min = min(position_min, position), position_max = max(position_max, position),
    speed_max = max(speed_max, |velocity|); returns max_i |position_i - position_start_i| (the drift)."""
    drift = 0.0
    for i in range(position.shape[0]):
        q = position[i]
        position_min[i] = min(position_min[i], q)
        position_max[i] = max(position_max[i], q)
        speed_max[i] = max(speed_max[i], abs(velocity[i]))
        drift = max(drift, abs(q - position_start[i]))
    return drift


@kernel
def any_nonzero(values):
    """True iff some value of the 1-D array is not 0 (NaN counts as non-zero, as numpy's any())."""
    for i in range(values.shape[0]):
        if values[i] != 0.0:
            return True
    return False
