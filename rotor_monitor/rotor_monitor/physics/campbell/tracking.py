"""Branch tracking over the speed grid: each solution's modes matched to the branches known so far.

Matching is by the modal assurance criterion (MAC) of the unit displacement shapes, with a small
penalty on the distance from the frequency each branch predicts (linear extrapolation), solved as an
assignment problem (``scipy.optimize.linear_sum_assignment``). :class:`_Tracker` proposes a matching
(:class:`_Plan`, with whether it is clear-cut) and commits it; the driver bisects a step whose plan
is not clear. Repeated roots are matched as a subspace (projected MAC) and branches born inside one
share an orthonormal basis of it until the pair splits. Also the small helpers the driver and the
single-speed labelling share (unit shapes, MAC pieces, relabelled copies of a solution).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from rotor_monitor.physics.types import ModalSolution, Mode, Whirl, builder, frozen_array

#: Weight of the frequency-distance penalty against 1 - MAC in the assignment cost.
FREQUENCY_WEIGHT = 0.2
#: Below this MAC a mode is not the continuation of a branch (a new branch starts).
MAC_MIN = 0.5
#: A match counts as clear when its MAC is at least this ...
MAC_CLEAR = 0.8
#: ... and the runner-up's cost exceeds RUNNER_UP_RATIO times its own plus COST_MARGIN.
RUNNER_UP_RATIO = 2.0
COST_MARGIN = 0.005
#: Roots closer than this (relative) are treated as one repeated root (shapes arbitrary).
DEGENERATE_RTOL = 1e-6


def _shapes(solution: ModalSolution) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(indices, eigenvalues, unit displacement shapes (n, m)) of a solution's modes."""
    n = solution.eigenvectors.shape[0] // 2
    idx = np.array([m.index for m in solution.modes], dtype=np.intp)
    lam = solution.eigenvalues[idx]
    psi = solution.eigenvectors[:n, idx]
    norm = np.sqrt(_abs2(psi).sum(axis=0))
    psi /= np.where(norm > 0, norm, 1.0)
    return idx, lam, psi


def _abs2(z: np.ndarray) -> np.ndarray:
    """|z|^2 without the square root."""
    return z.real * z.real + z.imag * z.imag


def _clusters(lam: np.ndarray) -> list[np.ndarray]:
    """Groups (size >= 2) of consecutive, practically equal eigenvalues (repeated roots)."""
    if lam.size < 2:
        return []
    close = np.abs(np.diff(lam)) <= DEGENERATE_RTOL * np.abs(lam[1:])
    if not close.any():
        return []
    out: list[np.ndarray] = []
    start = None
    for i, c in enumerate(close.tolist()):
        if c and start is None:
            start = i
        elif not c and start is not None:
            out.append(np.arange(start, i + 1))
            start = None
    if start is not None:
        out.append(np.arange(start, lam.size))
    return out


def _rel_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| / max(|a|, |b|), broadcast, in [0, 1] for frequencies; 0 where both are 0."""
    scale = np.maximum(np.abs(a), np.abs(b))
    return np.abs(a - b) / np.where(scale > 0, scale, 1.0)


def _whirl_majority(whirls: Sequence[Whirl]) -> Whirl:
    counts = Counter(w for w in whirls if w not in (Whirl.DEGENERATE, Whirl.REAL))
    if not counts:
        return whirls[0] if whirls else Whirl.DEGENERATE
    best = max(counts.values())
    for w in (Whirl.FORWARD, Whirl.BACKWARD, Whirl.MIXED, Whirl.PLANAR):
        if counts.get(w, 0) == best:
            return w
    return Whirl.DEGENERATE


def _frozen_own(a: np.ndarray, dtype: type) -> np.ndarray:
    """``frozen_array(a, dtype)`` without the copy when ``a`` is a fresh C-contiguous array of that
    dtype (the per-grid-speed arrays: thousands of them, nobody else holds them)."""
    if a.dtype == dtype and a.flags.c_contiguous and a.flags.owndata:
        a.setflags(write=False)
        return a
    return frozen_array(a, dtype=dtype)


def _relabel(solution: ModalSolution, branch_ids: Sequence[int]) -> ModalSolution:
    """A copy of ``solution`` whose modes carry ``branch_ids``.

    Hot path of the live monitor (assign_branches at every speed sample): the frozen value objects
    are copied field for field (through :func:`builder`) instead of re-running ``__init__``.
    """
    modes = []
    make = builder(Mode)
    for m, b in zip(solution.modes, branch_ids):
        new = make()
        new.index = m.index
        new.eigenvalue = m.eigenvalue
        new.frequency_rad_s = m.frequency_rad_s
        new.damping_ratio = m.damping_ratio
        new.log_decrement = m.log_decrement
        new.whirl = m.whirl
        new.branch = int(b)
        new.__class__ = Mode
        modes.append(new)
    out = object.__new__(ModalSolution)
    out.__dict__.update(solution.__dict__)
    out.__dict__["modes"] = tuple(modes)
    return out


@dataclass
class _Plan:
    """A proposed matching of one solution's modes to the branches (not yet committed)."""

    speed: float
    lam: np.ndarray
    psi: np.ndarray
    rows: np.ndarray  # branch per accepted pair
    cols: np.ndarray  # mode column per accepted pair
    clear: bool
    clusters: list[np.ndarray]
    q_of_col: dict[int, np.ndarray]  # orthonormal basis of a repeated root's subspace, by column


class _Tracker:
    """Branch memory: last unit shape, eigenvalue, slope d lambda/d Omega and speed per branch."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.count = 0
        cap = 64
        self.shapes = np.zeros((cap, n), dtype=complex)
        self.lam = np.zeros(cap, dtype=complex)
        self.slope = np.zeros(cap, dtype=complex)
        self.seen = np.full(cap, np.nan)
        self.group = np.full(cap, -1, dtype=np.intp)
        self.next_group = 0
        self.last_speed: float | None = None

    def _grow(self) -> None:
        cap = 2 * self.shapes.shape[0]
        for name in ("shapes", "lam", "slope", "seen", "group"):
            old = getattr(self, name)
            new = np.zeros((cap, *old.shape[1:]), dtype=old.dtype)
            if name == "seen":
                new[:] = np.nan
            if name == "group":
                new[:] = -1
            new[: old.shape[0]] = old
            setattr(self, name, new)

    def plan(self, speed: float, lam: np.ndarray, psi: np.ndarray) -> _Plan:
        clusters = _clusters(lam)
        q_of_col: dict[int, np.ndarray] = {}
        for cl in clusters:
            q, _ = np.linalg.qr(psi[:, cl])
            for c in cl.tolist():
                q_of_col[c] = q
        nb = self.count
        if nb == 0 or lam.size == 0:
            empty = np.zeros(0, dtype=np.intp)
            return _Plan(speed, lam, psi, empty, empty, True, clusters, q_of_col)
        s_conj = np.conj(self.shapes[:nb])
        mac = _abs2(s_conj @ psi)
        for cl in clusters:
            sub = np.sum(_abs2(s_conj @ q_of_col[int(cl[0])]), axis=1)
            mac[:, cl] = sub[:, None]
        groups = self.group[:nb]
        if self.next_group and (groups >= 0).any():
            for g in np.unique(groups[groups >= 0]).tolist():
                rows = np.flatnonzero(groups == g)
                mac[rows] = mac[rows].sum(axis=0)
        np.minimum(np.maximum(mac, 0.0, out=mac), 1.0, out=mac)  # clip to [0, 1], without np.clip's overhead
        # Tie-break: relative distance from the frequency each branch predicts (linear in speed).
        f_pred = np.abs((self.lam[:nb] + self.slope[:nb] * (speed - self.seen[:nb])).imag)
        f_new = np.abs(lam.imag)
        cost = np.abs(np.subtract.outer(f_pred, f_new))
        cost /= np.maximum(np.maximum.outer(f_pred, f_new), 1e-300)
        np.minimum(cost, 1.0, out=cost)
        cost *= FREQUENCY_WEIGHT
        cost += 1.0
        cost -= mac
        rows, cols = scipy.optimize.linear_sum_assignment(cost)
        mac_rc = mac[rows, cols]
        ok = mac_rc >= MAC_MIN
        clear = lam.size <= nb and bool(mac_rc.min() >= MAC_CLEAR)
        if rows.size and clear:
            # Runner-up margins, ignoring rivals that are the same repeated root / the same group.
            assigned = cost[rows, cols]
            rivals = cost.copy()
            rivals[rows, cols] = np.inf
            if clusters:
                for cl in clusters:
                    in_cl = np.isin(cols, cl)
                    rivals[np.ix_(rows[in_cl], cl)] = np.inf
            g_r = groups[rows]
            if self.next_group and (g_r >= 0).any():
                for g in np.unique(g_r[g_r >= 0]).tolist():
                    members = rows[g_r == g]
                    rivals[np.ix_(members, cols[g_r == g])] = np.inf
            runner = np.minimum(rivals[rows].min(axis=1), rivals[:, cols].min(axis=0))
            clear = bool(np.all(runner >= RUNNER_UP_RATIO * assigned + COST_MARGIN))
        return _Plan(speed, lam, psi, rows[ok], cols[ok], clear, clusters, q_of_col)

    def commit(self, plan: _Plan) -> np.ndarray:
        """Apply a plan; return the branch id of every mode column (new branches created)."""
        m = plan.lam.size
        ids = np.full(m, -1, dtype=np.intp)
        ids[plan.cols] = plan.rows
        rows, cols = plan.rows, plan.cols
        # Repeated roots first (they need the old shapes): project each old shape on the subspace.
        projected = {}
        for r, c in zip(rows.tolist(), cols.tolist()):
            q = plan.q_of_col.get(c)
            if q is not None:
                shape = q @ (np.conj(q).T @ self.shapes[r])
                norm = np.linalg.norm(shape)
                projected[r] = shape / norm if norm > 1e-6 else plan.psi[:, c]
        seen = self.seen[rows]
        moved = ~np.isnan(seen) & (seen != plan.speed)
        if moved.any():
            r_m = rows[moved]
            self.slope[r_m] = (plan.lam[cols[moved]] - self.lam[r_m]) / (plan.speed - seen[moved])
        self.shapes[rows] = plan.psi[:, cols].T
        self.lam[rows] = plan.lam[cols]
        self.seen[rows] = plan.speed
        if projected:
            for r, shape in projected.items():
                self.shapes[r] = shape
            plain = np.array([c not in plan.q_of_col for c in cols.tolist()], dtype=bool)
            self.group[rows[plain]] = -1
        else:
            self.group[rows] = -1
        # Unmatched modes start new branches; new members of a repeated root share its basis.
        fresh = np.flatnonzero(ids < 0)
        by_cluster: dict[int, list[int]] = {}
        for c in fresh.tolist():
            if self.count == self.shapes.shape[0]:
                self._grow()
            b = self.count
            self.count += 1
            ids[c] = b
            self.shapes[b] = plan.psi[:, c]
            self.lam[b] = plan.lam[c]
            self.slope[b] = 0.0
            self.seen[b] = plan.speed
            self.group[b] = -1
            q = plan.q_of_col.get(c)
            if q is not None:
                by_cluster.setdefault(id(q), []).append(b)
        for members in by_cluster.values():
            if len(members) < 2:
                continue
            q = plan.q_of_col[int(np.flatnonzero(ids == members[0])[0])]
            # Orthonormal basis vectors of the subspace not already claimed by matched branches.
            claimed = [
                self.shapes[r] for r, c in zip(plan.rows.tolist(), plan.cols.tolist()) if plan.q_of_col.get(c) is q
            ]
            basis = q
            if claimed:
                proj = np.array(claimed).T
                rest = basis - proj @ (np.conj(proj).T @ basis)
                u, _, _ = np.linalg.svd(rest, full_matrices=False)
                basis = u
            for k, b in enumerate(members):
                if k < basis.shape[1]:
                    self.shapes[b] = basis[:, k]
                self.group[b] = self.next_group
            self.next_group += 1
        self.last_speed = plan.speed
        return ids
