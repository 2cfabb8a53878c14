"""Variance components of a solved factor graph (Helmert / Foerstner estimation).

A group of whitened residual rows ``e_g`` (e.g. every odometry step's heading) whose
assumed covariance is right has ``E[e_g^T e_g] = r_g``, its redundancy: the number of
its rows less the part of them the solution absorbs, ``r_g = n_g - tr(N^-1 N_g)`` with
``N = A^T A`` the whole information matrix and ``N_g = A_g^T A_g`` the group's part
(``A`` the whitened Jacobian at the solution; Foerstner 1979, Koch "Parameter
estimation and hypothesis testing in linear models", section 3.6). The ratio
``e_g^T e_g / r_g`` is then the factor by which the group's variance was wrong;
rescaling each group's variance by it and solving again, a few rounds, is the iterated
estimate of the variance components.

Everything comes from gtsam's linearisation at the solution (its ``JacobianFactor``
blocks, robust weights included). Under a Huber kernel of threshold ``k`` (on the norm of
a factor's whitened residual) the squares are Huber's "proposal 2": each row's
``psi(e)^2 = (w e)^2``, a factor beyond ``k`` counting ``k^2`` in all however far off it
is (a wheel slip), against their expectation for normal residuals, ``beta`` per row
(:func:`huber_beta`), so ``factor = squares / (beta r)`` (Huber, "Robust statistics",
1981, section 7.7).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["VarianceComponents", "variance_components", "huber_beta", "information"]


def _chi2_cdf(x: float, d: int) -> float:
    """P(chi^2_d <= x) for odd or even ``d`` >= 1, by the recurrence
    ``F_{d+2}(x) = F_d(x) - (x/2)^(d/2) exp(-x/2) / Gamma(d/2 + 1)``."""
    if d % 2:
        f, m = math.erf(math.sqrt(x / 2)), 1
    else:
        f, m = 1.0 - math.exp(-x / 2), 2
    while m < d:
        f -= (x / 2) ** (m / 2) * math.exp(-x / 2) / math.gamma(m / 2 + 1)
        m += 2
    return f


def huber_beta(k: float, d: int) -> float:
    """``E[psi(e)_i^2]`` per row of a ``d``-row factor under a Huber kernel of threshold
    ``k`` on ``|e|``, ``e ~ N(0, I_d)``: ``E[min(|e|, k)^2] / d`` =
    ``F_{d+2}(k^2) + k^2 (1 - F_d(k^2)) / d`` (``|e|^2`` is chi-square with ``d``
    degrees of freedom and ``E[|e|^2; |e| < k] = d F_{d+2}(k^2)``); 1 when ``k`` is inf.

    Examples
    --------
    >>> round(huber_beta(2.0, 1), 4)  # one row: E[min(|e|, 2)^2]
    0.9205
    """
    if math.isinf(k):
        return 1.0
    x = k * k
    return _chi2_cdf(x, d + 2) + x * (1.0 - _chi2_cdf(x, d)) / d


@dataclass(frozen=True)
class VarianceComponents:
    """Per group: ``squares`` (sum of the rows' ``psi(e)^2``), ``expected`` (their
    expectation per unit of redundancy, sum of each row's ``beta`` weighted by its
    redundancy), ``redundancy`` (the group's share of the degrees of freedom), ``rows``
    and ``factor`` = squares / expected (the variance's correction factor; nan when the
    redundancy is ~0)."""

    squares: dict[str, float]
    expected: dict[str, float]
    redundancy: dict[str, float]
    rows: dict[str, int]

    @property
    def factor(self) -> dict[str, float]:
        return {
            g: (self.squares[g] / e if self.redundancy[g] > 1e-6 else float("nan"))
            for g, e in self.expected.items()
        }


def _offsets(dims: Mapping[int, int]) -> tuple[dict[int, int], int]:
    offset: dict[int, int] = {}
    n = 0
    for key, d in dims.items():
        offset[int(key)] = n
        n += int(d)
    return offset, n


def _blocks(
    lin: Any, dims: Mapping[int, int]
) -> Iterator[tuple[NDArray[np.float64], NDArray[np.float64], Any]]:
    """Each factor of the linearised graph ``lin``, in order: its whitened Jacobian
    ``A``, right-hand side ``b`` and the index (``np.ix_``) of its block in the dense
    information matrix whose columns are the keys' tangent coordinates in the order of
    ``dims``."""
    offset, _ = _offsets(dims)
    for i in range(lin.size()):
        f = lin.at(i)
        a, b = f.jacobian()
        cols = np.concatenate(
            [np.arange(offset[int(k)], offset[int(k)] + dims[int(k)]) for k in f.keys()]
        )
        yield np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64), np.ix_(cols, cols)


def information(
    graph: Any, values: Any, dims: Mapping[int, int]
) -> tuple[NDArray[np.float64], dict[int, int]]:
    """The dense information matrix ``A^T A`` of ``graph`` linearised at ``values``
    (each key's tangent coordinates, in the order of ``dims``; robust weights
    included) and each key's first column."""
    offset, n = _offsets(dims)
    info = np.zeros((n, n))
    for a, _, ix in _blocks(graph.linearize(values), dims):
        info[ix] += a.T @ a
    return info, offset


def variance_components(
    graph: Any,
    values: Any,
    row_groups: Sequence[Sequence[str | None] | None],
    dims: Mapping[int, int],
    robust_k: float = math.inf,
) -> VarianceComponents:
    """The variance components of ``graph`` (a ``gtsam.NonlinearFactorGraph``) at
    ``values``.

    Parameters
    ----------
    graph, values : the graph and its solution
    row_groups : one entry per factor of ``graph``, in order: None (the factor counts
        in ``N`` only, e.g. a prior) or one group name (or None) per residual row
    dims : the tangent dimension of each key
    robust_k : the Huber threshold of the factors in the groups (inf: none)
    """
    lin = graph.linearize(values)
    if lin.size() != len(row_groups):
        raise ValueError(f"{lin.size()} factors but {len(row_groups)} row groups")
    _, n = _offsets(dims)
    info = np.zeros((n, n))
    part: dict[str, NDArray[np.float64]] = {}
    squares: dict[str, float] = {}
    rows: dict[str, int] = {}
    betas: dict[str, list[float]] = {}
    for i, (a, b, ix) in enumerate(_blocks(lin, dims)):
        info[ix] += a.T @ a
        groups = row_groups[i]
        if groups is None:
            continue
        if len(groups) != a.shape[0]:
            raise ValueError(f"factor {i}: {a.shape[0]} rows but {len(groups)} group names")
        # b = sqrt(w) e; beyond k, |b|^2 = k |e| and w = k / |e| = k^2 / |b|^2
        bb = float(b @ b)
        w = robust_k * robust_k / bb if bb > robust_k * robust_k else 1.0
        beta = huber_beta(robust_k, a.shape[0])
        for g in sorted(set(x for x in groups if x is not None)):
            sel = np.array([x == g for x in groups])
            ag = a[sel]
            if g not in part:
                part[g] = np.zeros((n, n))
                squares[g] = 0.0
                rows[g] = 0
                betas[g] = []
            part[g][ix] += ag.T @ ag
            squares[g] += w * float(b[sel] @ b[sel])
            rows[g] += int(sel.sum())
            betas[g].append(beta)
    cov = np.linalg.inv(info)
    redundancy = {g: rows[g] - float(np.sum(cov * part[g])) for g in part}
    # every factor of a group has the same number of rows here, so beta is one number
    expected = {g: redundancy[g] * float(np.mean(betas[g])) for g in part}
    return VarianceComponents(squares=squares, expected=expected, redundancy=redundancy, rows=rows)
