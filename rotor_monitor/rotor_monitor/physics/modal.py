"""From eigenvalues and eigenvectors of the state matrix to classified whirl modes.

Whirl sense. For a root lambda = sigma + i omega (omega > 0) with shape x = X e^{lambda t},
y = Y e^{lambda t} at a node, the physical orbit is the real part. Writing X = |X| e^{i a},
Y = |Y| e^{i b}, the angular rate x y' - y x' equals -omega |X| |Y| sin(b - a) e^{2 sigma t}
(the sigma terms cancel), and |X| |Y| sin(b - a) = Im(conj(X) Y). So the orbit turns from +x
towards +y (forward, with the spin) exactly when Im(conj(X) Y) < 0: e.g. x = cos wt, y = sin wt
has Y = -i X. The normalised value s = 2 Im(conj(X) Y) / (|X|^2 + |Y|^2) is -1 for a circular
forward orbit, +1 for a circular backward one and 0 for a straight line.

Repeated roots (isotropic support at rest, or any symmetric case where forward and backward
coincide) have eigenvectors that are arbitrary combinations of the pair: their sense is decided
by round-off, so they are labelled DEGENERATE. Straight-line orbits at every significant node
(anisotropic support without gyroscopic coupling) are labelled PLANAR for the same reason.

Many speeds at once (a Campbell grid): :func:`classify_stack` does the numeric part for a stack
of eigen-solutions in whole-array operations (a worker thread can run it), :func:`solutions_of_stack`
builds the ModalSolutions; together (:func:`classify_many`) they give the same bits as classify.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rotor_monitor.physics.types import BearingCoefficients, ModalSolution, Mode, Whirl, builder, value_of

_TWO_PI = 2.0 * np.pi
#: Two roots count as repeated when |lambda_i - lambda_j| <= this times |lambda_i|.
DEGENERATE_RTOL = 1e-6
#: Nodes whose orbit amplitude is below this fraction of the largest are ignored for whirl.
NEGLIGIBLE_AMPLITUDE = 1e-3
#: |s| below this is a straight-line orbit (no sense).
PLANAR_TOL = 1e-6


def mac(a: np.ndarray, b: np.ndarray) -> np.ndarray | float:
    """Modal assurance criterion |a^H b|^2 / ((a^H a)(b^H b)) of complex shapes, in [0, 1].

    Vectors give a float; matrices (n, k) and (n, m) of column shapes give the (k, m) table.
    """
    a = np.asarray(a)
    b = np.asarray(b)
    num = np.abs(np.conj(a).T @ b) ** 2
    na = np.real(np.sum(np.conj(a) * a, axis=0))
    nb = np.real(np.sum(np.conj(b) * b, axis=0))
    den = np.multiply.outer(na, nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)
    if out.ndim == 0:
        return float(out)
    return out


def normalise_eigenvectors(vectors: np.ndarray, n_dof: int) -> np.ndarray:
    """Scale each column so its displacement part has unit 2-norm and its largest translation
    (x or y at some node) is real and positive. Deterministic; works in place on ``vectors``."""
    disp = vectors[:n_dof]
    trans = disp.reshape(n_dof // 4, 4, -1)[:, :2, :].reshape(-1, disp.shape[1])
    mag2 = trans.real**2 + trans.imag**2
    idx = np.argmax(mag2, axis=0)
    cols = np.arange(disp.shape[1])
    ref = trans[idx, cols]
    denom = np.sqrt(mag2[idx, cols]) * np.linalg.norm(disp, axis=0)
    if not np.all(denom > 0):  # no translation at all (pure tilt) or a zero column: unit phase
        ref = np.where(denom > 0, ref, 1.0)
        denom = np.where(denom > 0, denom, np.maximum(np.linalg.norm(disp, axis=0), 1e-300))
    # conj(ref) ref is exactly real in IEEE arithmetic, so the reference entry comes out real.
    vectors *= np.conj(ref) / denom
    return vectors


def whirl_of_shapes(shapes: np.ndarray, unit_norm: bool = False) -> list[Whirl]:
    """Whirl sense of displacement shapes (n_dof, k) of roots with Im(lambda) > 0.

    Per node s = 2 Im(conj(X) Y) / (|X|^2 + |Y|^2); nodes below NEGLIGIBLE_AMPLITUDE of the largest
    orbit are ignored, |s| < PLANAR_TOL decides nothing. A shape without any translation (pure tilt)
    is judged by the orbit of the axis slope (dx/dz, dy/dz) = (theta_y, -theta_x) instead.
    ``unit_norm`` says the columns already have unit 2-norm (as :func:`normalise_eigenvectors` leaves them).
    """
    return [_WHIRL_CODES[c] for c in _whirl_codes_rows(shapes.T, unit_norm).tolist()]


_WHIRL_CODES = (Whirl.PLANAR, Whirl.FORWARD, Whirl.BACKWARD, Whirl.MIXED)  # by fwd + 2 bwd


def _rates(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """|lambda|, damping ratio -Re/|lambda| (0 at lambda = 0) and log decrement -2 pi Re/|Im| (inf for
    a real root), elementwise over any array of roots: one formula for classify and classify_stack."""
    re, im = values.real, values.imag
    absval = np.abs(values)
    zeta = np.divide(-re, absval, out=np.zeros_like(re), where=absval > 0)
    logdec = np.divide(-2.0 * np.pi * re, np.abs(im), out=np.full_like(re, np.inf), where=im != 0)
    return absval, zeta, logdec


def classify(
    speed_rad_s: float,
    eigenvalues: np.ndarray,
    eigenvectors: np.ndarray,
    n_dof: int,
    bearings: Sequence[BearingCoefficients] = (),
) -> ModalSolution:
    """Sort, normalise and classify a full eigen-solution of the 2n x 2n state matrix.

    Eigenvalues are ordered by |Im|, then Im > 0 first, then Re. Complex roots with Im > 0 become
    ``modes`` (sorted by frequency), real roots ``overdamped`` (Whirl.REAL); the Im < 0 partners
    stay in the arrays only.
    """
    eigenvalues = np.asarray(eigenvalues, dtype=complex)  # numpy returns real arrays when all roots are
    order = np.lexsort((eigenvalues.real, -eigenvalues.imag, np.abs(eigenvalues.imag)))
    values = eigenvalues[order]
    vectors = normalise_eigenvectors(np.asarray(eigenvectors, dtype=complex)[:, order], n_dof)
    values.setflags(write=False)
    vectors.setflags(write=False)

    im = values.imag
    absval, zeta, logdec = _rates(values)

    pos = np.flatnonzero(im > 0)
    real_idx = np.flatnonzero(im == 0)

    whirls = whirl_of_shapes(vectors[:n_dof, pos], unit_norm=True) if pos.size else []
    if pos.size > 1:
        lam = values[pos]
        close = np.abs(np.diff(lam)) <= DEGENERATE_RTOL * absval[pos][1:]
        if close.any():
            degenerate = np.zeros(pos.size, dtype=bool)
            degenerate[1:] |= close
            degenerate[:-1] |= close
            for k in np.flatnonzero(degenerate).tolist():
                whirls[k] = Whirl.DEGENERATE

    modes = tuple(
        map(
            _mode,
            pos.tolist(),
            values[pos].tolist(),
            im[pos].tolist(),
            zeta[pos].tolist(),
            logdec[pos].tolist(),
            whirls,
        )
    )
    overdamped = tuple(
        _mode(i, v, 0.0, z, d, Whirl.REAL)
        for i, v, z, d in zip(
            real_idx.tolist(), values[real_idx].tolist(), zeta[real_idx].tolist(), logdec[real_idx].tolist()
        )
    )
    return ModalSolution(float(speed_rad_s), values, vectors, modes, overdamped, tuple(bearings))


def _mode(index: int, eigenvalue: complex, frequency: float, zeta: float, logdec: float, whirl: Whirl) -> Mode:  # noqa: PLR0917
    """Mode(index, eigenvalue, frequency, zeta, logdec, whirl) without the frozen-dataclass __init__.

    Same object as the constructor gives (fields set in the instance dict, branch -1), about three
    times faster; it matters because a solve builds ~25 of them per speed point.
    """
    return value_of(  # type: ignore[return-value]
        Mode,
        index=index,
        eigenvalue=complex(eigenvalue),
        frequency_rad_s=frequency,
        damping_ratio=zeta,
        log_decrement=logdec,
        whirl=whirl,
        branch=-1,
    )


def modes_from_roots(
    indices: Sequence[int], roots: Sequence[complex], whirls: Sequence[Whirl], branches: Sequence[int]
) -> list[Mode]:
    """Modes for roots (Im > 0) whose whirl and branch are known from elsewhere (a labelled solve).

    Scalar math, one Mode at a time: the engine builds a handful per sample, where numpy's per-call
    cost on such short arrays is more than the arithmetic.
    """
    out = []
    make = builder(Mode)  # value_of, inlined (a handful per sample)
    for index, lam, whirl, branch in zip(indices, roots, whirls, branches):
        lam = complex(lam)
        re, im = lam.real, lam.imag
        mode = make()
        mode.index = int(index)
        mode.eigenvalue = lam
        mode.frequency_rad_s = im
        mode.damping_ratio = -re / abs(lam)
        mode.log_decrement = -_TWO_PI * re / im
        mode.whirl = whirl
        mode.branch = int(branch)
        mode.__class__ = Mode
        out.append(mode)
    return out


# --------------------------------------------------------------------------- many speeds at once


@dataclass(frozen=True)
class ClassifiedStack:
    """The numeric part of :func:`classify` for a stack of k eigen-solutions, no per-mode objects.

    ``values`` (k, 2n) and ``vectors`` (k, 2n, 2n) are sorted and normalised as classify leaves
    them (read-only). The oscillating roots (Im > 0) of all k solutions are concatenated in solution
    then column order (``pos_*``, ``pos_counts`` per solution), and so are the real roots (``real_*``).
    ``pos_whirl`` holds codes into ``WHIRL_BY_CODE``.
    """

    values: np.ndarray
    vectors: np.ndarray
    pos_counts: np.ndarray
    pos_index: np.ndarray
    pos_values: np.ndarray
    pos_zeta: np.ndarray
    pos_logdec: np.ndarray
    pos_whirl: np.ndarray
    real_counts: np.ndarray
    real_index: np.ndarray
    real_values: np.ndarray
    real_zeta: np.ndarray
    real_logdec: np.ndarray


#: Whirl by code: fwd + 2 bwd as in whirl_of_shapes, and 4 for a repeated root.
WHIRL_BY_CODE = (*_WHIRL_CODES, Whirl.DEGENERATE)


def classify_stack(eigenvalues: np.ndarray, eigenvectors: np.ndarray, n_dof: int) -> ClassifiedStack:
    """Sort, normalise and classify k eigen-solutions ((k, 2n) values, (k, 2n, 2n) vectors) at once.

    Whole-stack array operations only (numpy releases the GIL for them, so a worker thread can run
    this beside Python work). Every operation is the one :func:`classify` does per solution,
    elementwise or reduced in the same order, so the results are the same bits
    (test/test_campbell_batch.py compares them with ==).
    """
    eigenvalues = np.asarray(eigenvalues, dtype=complex)
    eigenvectors = np.asarray(eigenvectors, dtype=complex)
    k, n2 = eigenvalues.shape
    order = np.lexsort((eigenvalues.real, -eigenvalues.imag, np.abs(eigenvalues.imag)), axis=-1)
    values = np.take_along_axis(eigenvalues, order, axis=1)
    # Column-major per matrix, as classify's ``vectors[:, order]`` leaves a single one: the in-place
    # scaling and later reductions then run the same numpy loops, so the bits agree.
    vectors = np.take_along_axis(eigenvectors.transpose(0, 2, 1), order[:, :, None], axis=1).transpose(0, 2, 1)
    _normalise_stack(vectors, n_dof)
    values.setflags(write=False)
    vectors.setflags(write=False)

    im = values.imag
    absval, zeta, logdec = _rates(values)

    pos = im > 0
    real = im == 0
    rows = np.nonzero(pos)[0]
    pos_values = values[pos]
    # Shapes of the oscillating roots as rows (m, n_dof); whirl per row as whirl_of_shapes per column.
    shapes = vectors[:, :n_dof, :].transpose(0, 2, 1)[pos]
    code = _whirl_codes_rows(shapes)
    if rows.size > 1:
        lam = pos_values
        close = (np.abs(lam[1:] - lam[:-1]) <= DEGENERATE_RTOL * absval[pos][1:]) & (rows[1:] == rows[:-1])
        if close.any():
            degenerate = np.zeros(rows.size, dtype=bool)
            degenerate[1:] |= close
            degenerate[:-1] |= close
            code[degenerate] = 4
    cols = np.broadcast_to(np.arange(n2), (k, n2))
    return ClassifiedStack(
        values=values,
        vectors=vectors,
        pos_counts=pos.sum(axis=1),
        pos_index=cols[pos],
        pos_values=pos_values,
        pos_zeta=zeta[pos],
        pos_logdec=logdec[pos],
        pos_whirl=code,
        real_counts=real.sum(axis=1),
        real_index=cols[real],
        real_values=values[real],
        real_zeta=zeta[real],
        real_logdec=logdec[real],
    )


def _normalise_stack(vectors: np.ndarray, n_dof: int) -> None:
    """:func:`normalise_eigenvectors` on every matrix of a (k, 2n, 2n) stack, in place."""
    k, _, m = vectors.shape
    disp = vectors[:, :n_dof]
    trans = disp.reshape(k, n_dof // 4, 4, m)[:, :, :2, :].reshape(k, 2 * (n_dof // 4), m)
    mag2 = trans.real**2 + trans.imag**2
    idx = np.argmax(mag2, axis=1)[:, None, :]
    ref = np.take_along_axis(trans, idx, axis=1)[:, 0, :]
    norm = np.linalg.norm(disp, axis=1)
    denom = np.sqrt(np.take_along_axis(mag2, idx, axis=1)[:, 0, :]) * norm
    if not np.all(denom > 0):
        ref = np.where(denom > 0, ref, 1.0)
        denom = np.where(denom > 0, denom, np.maximum(norm, 1e-300))
    vectors *= (np.conj(ref) / denom)[:, None, :]


def _whirl_codes_rows(shapes: np.ndarray, unit_norm: bool = True) -> np.ndarray:
    """Whirl codes (fwd + 2 bwd, into ``_WHIRL_CODES``) of displacement shapes given as rows (m, n_dof).

    The one implementation of :func:`whirl_of_shapes` (which passes its columns as rows) and of the
    stacked classification; ``unit_norm`` as there.
    """
    x, y = shapes[:, 0::4], shapes[:, 1::4]
    xr, xi, yr, yi = x.real, x.imag, y.real, y.imag
    amp = xr * xr + xi * xi + yr * yr + yi * yi
    peak = amp.max(axis=1, initial=-np.inf)[:, None]
    if unit_norm:
        tilt = peak <= 1e-24
    else:
        tilt = peak <= 1e-24 * (np.linalg.norm(shapes, axis=1) ** 2)[:, None]
    if np.any(tilt):
        x = np.where(tilt, shapes[:, 3::4], x)
        y = np.where(tilt, -shapes[:, 2::4], y)
        xr, xi, yr, yi = x.real, x.imag, y.real, y.imag
        amp = xr * xr + xi * xi + yr * yr + yi * yi
        peak = amp.max(axis=1, initial=-np.inf)[:, None]
    cross2 = 2.0 * (xr * yi - xi * yr)  # 2 Im(conj(X) Y)
    significant = amp > (NEGLIGIBLE_AMPLITUDE**2) * peak
    limit = PLANAR_TOL * amp
    fwd = np.any(significant & (cross2 < -limit), axis=1)
    bwd = np.any(significant & (cross2 > limit), axis=1)
    return fwd + 2 * bwd.astype(np.intp)


def solutions_of_stack(
    stack: ClassifiedStack, speeds_rad_s: Sequence[float], bearings: Sequence[Sequence[BearingCoefficients]]
) -> list[ModalSolution]:
    """The k ModalSolutions of a classified stack (what :func:`classify` gives for each)."""
    modes = list(
        map(
            _mode,
            stack.pos_index.tolist(),
            stack.pos_values.tolist(),
            stack.pos_values.imag.tolist(),
            stack.pos_zeta.tolist(),
            stack.pos_logdec.tolist(),
            [WHIRL_BY_CODE[c] for c in stack.pos_whirl.tolist()],
        )
    )
    real = Whirl.REAL
    overdamped = [
        _mode(i, v, 0.0, z, d, real)
        for i, v, z, d in zip(
            stack.real_index.tolist(),
            stack.real_values.tolist(),
            stack.real_zeta.tolist(),
            stack.real_logdec.tolist(),
        )
    ]
    out = []
    p = r = 0
    for j, (speed, n_pos, n_real) in enumerate(
        zip(speeds_rad_s, stack.pos_counts.tolist(), stack.real_counts.tolist())
    ):
        out.append(
            ModalSolution(
                float(speed),
                stack.values[j],
                stack.vectors[j],
                tuple(modes[p : p + n_pos]),
                tuple(overdamped[r : r + n_real]),
                tuple(bearings[j]),
            )
        )
        p += n_pos
        r += n_real
    return out


def classify_many(
    speeds_rad_s: Sequence[float],
    eigenvalues: np.ndarray,
    eigenvectors: np.ndarray,
    n_dof: int,
    bearings: Sequence[Sequence[BearingCoefficients]],
) -> list[ModalSolution]:
    """:func:`classify` of k eigen-solutions ((k, 2n) values, (k, 2n, 2n) vectors), same results."""
    return solutions_of_stack(classify_stack(eigenvalues, eigenvectors, n_dof), speeds_rad_s, bearings)
