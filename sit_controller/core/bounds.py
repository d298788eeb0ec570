"""The safe-set test of the state judgement (sit_controller.ros.decisions.state_input), compiled: one call per
state instead of a dozen numpy calls."""
from sit_controller.core.jit import kernel


@kernel
def all_inside(values, lo, hi):
    """True iff every lo <= value <= hi (so also finite: NaN fails both comparisons)."""
    for i in range(values.shape[0]):
        for j in range(values.shape[1]):
            if not lo[i, j] <= values[i, j] <= hi[i, j]:
                return False
    return True


@kernel
def gather_inside(position, velocity, index, out, lo, hi):
    """out = [position[index]; velocity[index]] in place, then all_inside(out, lo, hi): a state's
    configured joints taken from a message and tested in one call."""
    for k in range(index.size):
        out[0, k] = position[index[k]]
        out[1, k] = velocity[index[k]]
    return all_inside(out, lo, hi)
