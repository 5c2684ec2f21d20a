"""Which braid kernel runs: ``numba`` (compiled, the default) or ``numpy`` (the
reference implementation, kept for comparison and for machines where the
compiled one misbehaves). Chosen by the environment variable ``BRAID_KERNEL``
when the first decision is made; both give bitwise the same decisions (the
tests compare them on random and recorded batches).

The compiled functions are cached on disk beside their module (numba's
``cache=True``), so a process loads them instead of compiling them again.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

#: the environment variable that chooses the kernel
VARIABLE = "BRAID_KERNEL"
#: the kernels one can choose, the default first
KERNELS = ("numba", "numpy")

_chosen: list[str] = []


def current() -> str:
    """The kernel in use: ``BRAID_KERNEL`` (default ``numba``), read once.
    ValueError naming the variable and the allowed values otherwise."""
    if not _chosen:
        value = os.environ.get(VARIABLE, KERNELS[0]).strip() or KERNELS[0]
        if value not in KERNELS:
            raise ValueError(
                f"environment variable {VARIABLE}={value!r}: allowed {', '.join(KERNELS)}"
            )
        _chosen.append(value)
    return _chosen[0]


def reset() -> None:
    """Forget the kernel chosen: the next :func:`current` reads ``BRAID_KERNEL`` again."""
    _chosen.clear()


def compiled() -> bool:
    """Whether the compiled (numba) kernel is in use."""
    return current() == "numba"


@contextmanager
def using(kind: str) -> Iterator[None]:
    """Run the block with kernel ``kind`` (tests and benchmarks compare the two)."""
    if kind not in KERNELS:
        raise ValueError(f"kernel {kind!r}: allowed {', '.join(KERNELS)}")
    before = current()
    _chosen[0] = kind
    try:
        yield
    finally:
        _chosen[0] = before
