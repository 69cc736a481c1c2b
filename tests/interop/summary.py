"""Long arrays as a summary, for tests that check meshes without a megabyte of JSON each."""
import math


def summarise(value):
    """Long arrays (meshes) as their length, finiteness and per-axis range, so that a test can
    check them without a megabyte of JSON per message."""
    if isinstance(value, dict):
        return {k: summarise(v) for k, v in value.items()}
    if isinstance(value, list) and len(value) > 1000:
        if all(isinstance(v, float) for v in value):
            axes = [value[k::3] for k in range(3)] if len(value) % 3 == 0 else [value]
            return {'len': len(value), 'finite': all(math.isfinite(v) for v in value),
                    'min': [min(a) for a in axes], 'max': [max(a) for a in axes]}
        if all(isinstance(v, dict) and set(v) == {'x', 'y', 'z'} for v in value):
            return {'len': len(value), 'min': [min(p[a] for p in value) for a in 'xyz'], 'max': [max(p[a] for p in value) for a in 'xyz']}
        return {'len': len(value), 'max': max(value) if all(isinstance(v, int) for v in value) else None}
    return value
