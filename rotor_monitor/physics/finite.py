"""One check for every command: a result the physics could not make finite is an error, not ``nan``.

Values that pass the config loader one by one can still be absurd together (a 1e300 Pa s oil, a
1e300 permeability): the formulas then overflow to inf or nan. Instead of printing such cells (or
"model holds from nan rad/s") with exit status 0, every command that shows results calls
:func:`require_finite`, which raises one :class:`ModelNotApplicable` naming what was not finite
and the config keys that most likely caused it.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from rotor_monitor.errors import ModelNotApplicable


def require_finite(values: Iterable[float] | np.ndarray | float, what: str, keys: str) -> None:
    """Raise ModelNotApplicable unless every number in ``values`` is finite.

    ``what`` names the quantity ("bearing at node 0: kxx"), ``keys`` the config keys to check.
    """
    arr = np.asarray(values if not isinstance(values, Iterable) else list(values), dtype=complex).ravel()
    bad = ~np.isfinite(arr)
    if bad.any():
        first = arr[np.flatnonzero(bad)[0]]
        shown = repr(float(first.real)) if first.imag == 0 else repr(complex(first))
        raise ModelNotApplicable(f"the physics gives no finite answer for these values: {what} = {shown}; check {keys}")
