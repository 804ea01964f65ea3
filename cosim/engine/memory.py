"""Naming a MemoryError that an FMU's wrapper reports without naming it (pythonfmu's says "unknown error"):
from what this process measured, its peak address space against its limit (RLIMIT_AS)."""

try:
    import resource
except ImportError:  # no resource module, and no address-space limits, on Windows
    resource = None


def memory_note(margin: int = 64 << 20) -> str | None:
    """One sentence when this process's address space came within `margin` bytes of its limit (RLIMIT_AS), else None.

    Parameters
    ----------
    margin : int
        Bytes below the limit that count as reaching it.

    Returns
    -------
    str or None
        "MemoryError: this process ran out of memory (its address space reached P MiB of its L MiB limit)".
    """
    if resource is None:
        return None
    limit = resource.getrlimit(resource.RLIMIT_AS)[0]
    if limit == resource.RLIM_INFINITY:
        return None
    try:
        with open("/proc/self/status") as status:
            peak = next(int(line.split()[1]) * 1024 for line in status if line.startswith("VmPeak:"))
    except (OSError, StopIteration, ValueError):
        return None
    if peak < limit - margin:
        return None
    return (f"MemoryError: this process ran out of memory (its address space reached {peak >> 20} MiB of its "
            f"{limit >> 20} MiB limit)")
