"""The controller node's 1 kHz path: transport (fast / stock behind one interface), rt (the dedicated
loop, raw takes, executor thread), cdr (serialized messages), raw_state (serialized states judged in one
compiled call), good_path (an armed node's usual tick in one compiled call), telemetry (the per-tick
layout), threads (priorities, chrt prefix), warmup (the compiled entries into numba's cache)."""
