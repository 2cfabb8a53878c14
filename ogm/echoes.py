"""Echo extraction, direction finding and bistatic ranging (paper 3.1, DESIGN 7).

Per A-scan: zero-phase band-pass, cross-correlation with the stored excitation, Hilbert
envelope, normalisation, dead-zone and direct-signal gating, local maxima above the
threshold with parabolic refinement. Per (pose, arrangement): each peak on R1 is paired
with a peak on R2 within the largest possible inter-receiver delay; the receiver that
hears the echo first gives the side; the range follows from the bistatic geometry with the
arrival time and offset of that receiver:

    forward:  2 z = x_R + sqrt(L^2 - y_R^2),   backward: 2 z = -x_R + sqrt(L^2 - y_R^2),
    L = c_g t,  (x_R, y_R) = receiver offset minus generator offset (sensor frame).

R1 is the receiver with the larger sensor-frame x (it hears forward echoes first).
"""

from __future__ import annotations

import contextlib
import itertools
import math
import threading
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from .dataset import Dataset
from .errors import MappingInputError
from .matched import Template, analytic_xcorr, make_template, noise_power
from .params import MappingParams

__all__ = ["EchoTable", "extract_echoes", "envelopes", "find_peaks_refined", "ECHO_COLUMNS"]

#: Columns of the echo table, in file order.
ECHO_COLUMNS = (
    "pose",
    "arrangement",
    "direction",
    "range",
    "amplitude",
    "t1",
    "t2",
    "snr_db",
    "x",
    "y",
    "theta",
)
_DTYPES = {"pose": np.int32, "arrangement": np.int32, "direction": np.int8}
#: Blocks of poses read and processed ahead of the peak picking (worker threads; 2 was
#: no faster on 2 cores: the FFTs and compiled loops of one block use both).
PREFETCH = 1


@dataclass(frozen=True)
class EchoTable:
    """Detected echoes, one row each (all columns 1-D, same length).

    Attributes
    ----------
    pose, arrangement : int32
        Indices into the dataset's ``pose`` and ``arrangement``.
    direction : int8
        +1 forward (R1 heard it first), -1 backward.
    range : float64
        m, generator to reflector, reflector assumed perpendicular to the axis.
    amplitude : float64
        Envelope peak at the first receiver relative to the reference (1 = reference).
    t1, t2 : float64
        s, refined arrival times at R1 and R2.
    snr_db : float64
        dB, envelope peak over the RMS noise envelope (robust estimate from the median
        absolute value of the correlated trace); very large on noise-free data.
    x, y : float64
        m, generator world position.
    theta : float64
        rad, beam world direction of the echo: heading + arrangement (+ pi backward),
        wrapped to (-pi, pi].
    """

    pose: np.ndarray
    arrangement: np.ndarray
    direction: np.ndarray
    range: np.ndarray
    amplitude: np.ndarray
    t1: np.ndarray
    t2: np.ndarray
    snr_db: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray

    def __len__(self) -> int:
        return int(self.range.size)

    def columns(self) -> dict[str, np.ndarray]:
        """The table as ``{column: array}``."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_columns(cls, cols: dict[str, Any]) -> EchoTable:
        """Build from a mapping of columns (missing ones are an error)."""
        missing = [c for c in ECHO_COLUMNS if c not in cols]
        if missing:
            raise MappingInputError(f"echo table lacks columns {missing}")
        arrs = {c: np.asarray(cols[c], dtype=_DTYPES.get(c, np.float64)) for c in ECHO_COLUMNS}
        n = {a.shape for a in arrs.values()}
        if len(n) != 1 or len(next(iter(n))) != 1:
            raise MappingInputError(f"echo table columns differ in shape: {sorted(n)}")
        return cls(**arrs)


def _wrap(a: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    w = math.remainder(a, 2.0 * math.pi)
    return math.pi if w == -math.pi else w


def bandpass(a: np.ndarray, sample_rate: float, params: MappingParams) -> np.ndarray:
    """Zero-phase Butterworth band-pass (``sosfiltfilt``) of A-scans (last axis time),
    float64; records too short for the filter's padding pass through unchanged.

    Computed by :func:`ogm._echo_kernel.sosfiltfilt_rows` (SciPy's ``sosfiltfilt`` with
    its default odd padding, the same recursion, 4 records interleaved)."""
    from scipy.signal import butter, sosfilt_zi

    from ._echo_kernel import sosfiltfilt_rows

    nyq = 0.5 * sample_rate
    if params.band_high >= nyq:
        raise MappingInputError(
            f"mapping parameter 'band_high' = {params.band_high} Hz is not below the "
            f"Nyquist frequency {nyq} Hz"
        )
    sos = butter(
        params.filter_order,
        [params.band_low, params.band_high],
        "bandpass",
        fs=sample_rate,
        output="sos",
    )
    x = np.asarray(a)
    if x.dtype not in (np.float32, np.float64):
        x = x.astype(np.float64)
    if not x.shape[-1] > 3 * (2 * len(sos) + 1):
        return np.asarray(x, dtype=np.float64)
    # sosfiltfilt's default padding: 3 * ntaps, less the trailing zero coefficients
    ntaps = 2 * len(sos) + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum()))
    rows = np.ascontiguousarray(x.reshape(-1, x.shape[-1]))
    out = np.empty(rows.shape, dtype=np.float64)
    sosfiltfilt_rows(sos, sosfilt_zi(sos), rows, 3 * ntaps, out)
    return out.reshape(x.shape)


def envelopes(
    a: np.ndarray, excitation: np.ndarray, sample_rate: float, params: MappingParams
) -> tuple[np.ndarray, np.ndarray]:
    """Processed envelopes of A-scans (last axis time).

    Band-pass (zero-phase Butterworth, ``sosfiltfilt``), cross-correlation
    ``R[k] = sum_m x[k + m] e[m]`` (lag k <-> time sample k, so an echo delayed by tau
    peaks at t = tau), Hilbert envelope.

    Returns
    -------
    env : ndarray, same shape as ``a``, float64
    noise : ndarray, ``a.shape[:-1]``
        Robust RMS of the noise envelope: ``sqrt(2) * 1.4826 * median(|R|)``.
    """
    (z,) = analytic_xcorr(bandpass(a, sample_rate, params), [excitation])
    return _envelope_noise(z)


def _envelope_noise(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Envelope ``|z|`` and robust noise RMS of an analytic correlation (see envelopes)."""
    med = np.median(np.abs(z.real), axis=-1, overwrite_input=True)  # a copy already
    return np.abs(z), math.sqrt(2.0) * 1.4826 * med


def find_peaks_refined(
    env: np.ndarray, t0: float, fs: float, *, height: float, distance: int, start: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Local maxima of ``env[start:]`` at or above ``height``, at least ``distance``
    samples apart, refined by a parabola through the peak and its neighbours.

    Returns times (s, ``t0 + k / fs``) and refined peak values.
    """
    from scipy.signal import find_peaks

    seg = env[start:]
    k, _ = find_peaks(seg, height=height, distance=max(1, distance))
    k = k[(k > 0) & (k < seg.size - 1)]
    ym, y0, yp = seg[k - 1], seg[k], seg[k + 1]
    den = ym - 2.0 * y0 + yp
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.where(den < 0, 0.5 * (ym - yp) / den, 0.0)
    d = np.clip(d, -0.5, 0.5)
    amp = y0 - 0.25 * (ym - yp) * d
    return t0 + (start + k + d) / fs, amp


def _reference_level(ds: Dataset, p: MappingParams) -> float | None:
    """Envelope peak that maps to 0 dB, or None for per-A-scan direct normalisation."""
    if p.normalise_to == "value" or (p.reference_value is not None and p.normalise_to == "auto"):
        return float(p.reference_value)  # type: ignore[arg-type]
    if p.normalise_to in ("auto", "reference") and ds.reference is not None:
        env, _ = envelopes(ds.reference, ds.excitation, ds.sample_rate, p)
        peak = float(env.max())
        if not peak > 0:
            raise MappingInputError(f"{ds.path}: the 'reference' A-scan is all zero")
        return peak
    if p.normalise_to == "reference":
        raise MappingInputError(
            f"{ds.path}: normalise_to='reference' but the file has no 'reference' variable"
        )
    return None


def _template(ds: Dataset, p: MappingParams) -> Template | None:
    """The template of the two-echo fit (the dataset's reference echo, band-passed),
    when ``p.resolve_overlaps`` and the file has a reference."""
    if not p.resolve_overlaps or ds.reference is None:
        return None
    assert p.group_velocity is not None
    ref = bandpass(ds.reference, ds.sample_rate, p)
    if not np.abs(ref).max() > 0:
        raise MappingInputError(f"{ds.path}: the 'reference' A-scan is all zero")
    d_ref = float(ds.attrs.get("reference_distance", 1.0))
    return make_template(ref, 2.0 * d_ref / p.group_velocity)


def _split(
    c: np.ndarray, tpl: Template, sigma2: float, t: np.ndarray, amp: np.ndarray, t0: float,
    fs: float, thr: float,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Peaks (times s, amplitudes) of one receiver, each merged pair replaced by its
    first arrival (:func:`ogm.matched.split_peak` on the matched-filter output ``c``):
    the specular echo of a reflector is its shortest path, the later component a
    multipath arrival (edge + side wall) that biased the merged peak late. ``sigma2``:
    the noise power of ``c`` (:func:`ogm.matched.noise_power`)."""
    if not t.size:
        return t, amp
    from ._echo_kernel import split_peaks
    from .matched import K_NOISE, K_REL, SCREEN

    t_first = tpl.arrival(0.0, t0, fs)  # time of index 0 of c
    idx = np.ascontiguousarray((np.asarray(t) - t_first) * fs, dtype=np.float64)
    lo_sep, hi_sep, step = tpl.grid
    split, res = split_peaks(
        c, tpl.rho, tpl.width, lo_sep, hi_sep, step, idx, thr, sigma2, K_NOISE, K_REL, SCREEN
    )
    ts = np.array(t, dtype=np.float64)
    amps = np.array(amp, dtype=np.float64)
    if split.any():  # the first arrival is the specular echo; the later one, multipath
        ts[split] = tpl.arrival(res[split, 0], t0, fs)
        amps[split] = res[split, 1]
    return ts, amps  # aligned with the input peaks


def _agree(
    sa: tuple[np.ndarray, np.ndarray], oa: tuple[np.ndarray, np.ndarray],
    sb: tuple[np.ndarray, np.ndarray], ob: tuple[np.ndarray, np.ndarray], dmax: float,
) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:  # fmt: skip
    """Split peaks (``sa``, ``sb``: times and amplitudes per receiver, aligned with the
    originals ``oa``, ``ob``) kept only where the other receiver has a peak within the
    largest inter-receiver delay ``dmax`` of the new time; otherwise the original peak
    (a split on one receiver alone would break the pairing of an echo both heard)."""

    def keep(s: tuple[np.ndarray, np.ndarray], o: tuple[np.ndarray, np.ndarray],
             other: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        t, a = s[0].copy(), s[1].copy()
        for i in range(t.size):
            if t[i] != o[0][i] and not np.any(np.abs(other - t[i]) <= dmax):
                t[i], a[i] = o[0][i], o[1][i]
        order = np.argsort(t, kind="stable")
        return t[order], a[order]

    both = np.concatenate([sb[0], ob[0]])
    ka = keep(sa, oa, both)
    kb = keep(sb, ob, np.concatenate([ka[0], oa[0]]))
    return ka, kb


def _process_chunk(
    chunk: np.ndarray, excitation: np.ndarray, fs: float, p: MappingParams,
    tpl: Template | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:  # fmt: skip
    """Envelopes, the real part of the analytic excitation correlation (for the noise
    estimate) and, with a template, the matched-filter output of a block of A-scans
    (last axis time): one band-pass and one forward FFT shared by the excitation
    correlation and the matched filter; the same numbers as :func:`envelopes` and
    :func:`ogm.matched.analytic_xcorr` up to rounding."""
    from scipy import fft as sfft

    from .matched import _analytic_ifft

    lead, n_t = chunk.shape[:-1], chunk.shape[-1]
    xbp = bandpass(chunk, fs, p).reshape(-1, n_t)
    ex = np.asarray(excitation, dtype=np.float64)
    wt = None if tpl is None else np.asarray(tpl.wave, dtype=np.float64)
    shift = 0 if tpl is None else tpl.shift(fs)
    longest = ex.size if wt is None else max(ex.size, wt.size)
    # as analytic_xcorr (the Hilbert part depends on the padded length)
    n = sfft.next_fast_len(n_t + longest + abs(shift), real=False)
    spec_x = sfft.rfft(xbp, n, axis=-1, workers=-1)
    z = _analytic_ifft(spec_x, sfft.rfft(ex, n), n)
    env = np.abs(z[:, :n_t])
    zr = z[:, :n_t].real
    if wt is None:
        return env.reshape(*lead, n_t), zr.reshape(*lead, n_t), None
    # the template placed circularly at lag -shift, w'[(m - shift) mod n] = w[m], so that
    # index j of the inverse FFT is lag j - shift (no copy of the lags afterwards)
    wc = np.zeros(n)
    wc[(np.arange(wt.size) - shift) % n] = wt
    mf = _analytic_ifft(spec_x, sfft.rfft(wc, n), n)[:, :n_t]
    return env.reshape(*lead, n_t), zr.reshape(*lead, n_t), mf.reshape(*lead, n_t)


def extract_echoes(ds: Dataset, params: MappingParams | None = None) -> EchoTable:
    """Echoes of every A-scan of a dataset.

    Parameters
    ----------
    ds : Dataset
        From :func:`ogm.read_dataset`. Needs exactly two receivers.
    params : MappingParams, optional
        Defaults: :meth:`MappingParams.from_dataset`.

    Returns
    -------
    EchoTable
        Rows ordered by pose, arrangement, direction (+1 first), range.

    Raises
    ------
    MappingInputError
        Not two receivers, receivers at the same sensor-frame x, the direct signal in
        the dead zone with no reference to normalise to, or a parameter out of range.
    """
    p = (params or MappingParams.from_dataset(ds)).resolved(ds)
    assert p.group_velocity is not None and p.dead_zone is not None
    assert p.min_separation is not None
    c = p.group_velocity
    fs = ds.sample_rate
    rx = ds.receiver_offset - ds.generator_offset
    if rx.shape[0] != 2:
        raise MappingInputError(f"{ds.path}: need exactly 2 receivers, found {rx.shape[0]}")
    i1, i2 = (0, 1) if rx[0, 0] > rx[1, 0] else (1, 0)
    if rx[0, 0] == rx[1, 0]:
        raise MappingInputError(
            f"{ds.path}: receivers share sensor-frame x = {rx[0, 0]} m; the side of an echo "
            "cannot be told"
        )
    (x1, y1), (x2, y2) = rx[i1], rx[i2]
    dmax = float(np.hypot(x1 - x2, y1 - y2)) / c + p.pair_tolerance
    burst = ds.excitation.size / fs
    t_direct = np.hypot(rx[:, 0], rx[:, 1]) / c
    t0 = float(ds.time[0])
    gate_t = max(p.dead_zone, float(t_direct.max()) + burst)
    start = max(0, int(math.ceil((gate_t - t0) * fs)))
    distance = int(round(p.min_separation * fs))
    ref = _reference_level(ds, p)
    tpl = _template(ds, p)
    if ref is None and p.dead_zone >= float(t_direct.min()) + burst:
        raise MappingInputError(
            f"{ds.path}: the direct signal lies in the dead zone ({p.dead_zone} s) and the "
            "file has no 'reference'; give reference_value"
        )
    thr = p.threshold
    nmax = p.echoes_per_direction
    cols: dict[str, list[Any]] = {k: [] for k in ECHO_COLUMNS}
    chunks = ds.ascan.iter_chunks(16)
    turn = threading.Condition()
    reads = [0]  # blocks read so far

    def read_and_process(k: int) -> tuple[int, tuple[Any, ...]] | None:
        """Read block ``k`` of the file (jobs read in their submission order, one at a
        time, whichever thread runs them) and process it; None past the last block."""
        with turn:
            turn.wait_for(lambda: reads[0] == k)
            item = next(chunks, None)
            reads[0] += 1
            turn.notify_all()
        if item is None:
            return None
        env, zr, mf = _process_chunk(item[1], ds.excitation, fs, p, tpl)
        # with one reference level, every envelope normalised here (the same quotients)
        return item[0], (env, zr, mf, None if ref is None else env / ref)

    # PREFETCH worker threads read and process the next blocks (FFTs and compiled loops,
    # which release the GIL) while this thread picks, splits and pairs the peaks of the
    # current one. Job k reads block k and its result is used k-th, and every block is
    # processed alone and the same way, so the result does not depend on the threads.
    # On the way out the pool is shut down first, then the generator (and the file it
    # holds open) closed, also after an error.
    jobs = itertools.count()
    with contextlib.closing(chunks), ThreadPoolExecutor(max_workers=PREFETCH) as pool:
        pending = deque(pool.submit(read_and_process, next(jobs)) for _ in range(PREFETCH))
        while (done := pending.popleft().result()) is not None:
            pending.append(pool.submit(read_and_process, next(jobs)))
            ip0, (env_chunk, zr_chunk, mf_chunk, envn_chunk) = done
            # the noise estimates here, beside the worker's FFTs (np.median releases the GIL)
            med = np.median(np.abs(zr_chunk), axis=-1, overwrite_input=True)
            noise_chunk = math.sqrt(2.0) * 1.4826 * med
            mf_noise = None if mf_chunk is None or tpl is None else noise_power(mf_chunk, tpl)
            for j in range(env_chunk.shape[0]):
                ip = ip0 + j
                env_all, noise_all = env_chunk[j], noise_chunk[j]
                px, py, head = ds.pose[ip]
                for ia, arr in enumerate(ds.arrangement):
                    ang = head + arr
                    ca, sa = math.cos(ang), math.sin(ang)
                    g = ds.generator_offset
                    gx, gy = px + ca * g[0] - sa * g[1], py + sa * g[0] + ca * g[1]
                    levels = []
                    for ir in (i1, i2):
                        if ref is not None:
                            levels.append(ref)
                            continue
                        lo = max(0, int((t_direct[ir] - burst - t0) * fs))
                        hi = int((t_direct[ir] + burst - t0) * fs) + 1
                        lev = float(env_all[ia, ir, lo:hi].max()) if hi > lo else 0.0
                        if not lev > 0:
                            raise MappingInputError(
                                f"{ds.path}: pose {ip} arrangement {ia}: no direct signal to "
                                "normalise to; give reference_value"
                            )
                        levels.append(lev)
                    (ta, aa), (tb, ab) = (
                        find_peaks_refined(
                            env_all[ia, ir] / lev if envn_chunk is None else envn_chunk[j, ia, ir],
                            t0,
                            fs,
                            height=thr,
                            distance=distance,
                            start=start,
                        )
                        for ir, lev in zip((i1, i2), levels, strict=True)
                    )
                    if tpl is not None:
                        assert mf_chunk is not None and mf_noise is not None
                        n1, n2 = (float(mf_noise[j, ia, i]) for i in (i1, i2))
                        split1 = _split(mf_chunk[j, ia, i1], tpl, n1, ta, aa, t0, fs, thr)
                        split2 = _split(mf_chunk[j, ia, i2], tpl, n2, tb, ab, t0, fs, thr)
                        (ta, aa), (tb, ab) = _agree(split1, (ta, aa), split2, (tb, ab), dmax)
                    found = _pair(ta, aa, tb, ab, c, (x1, y1), (x2, y2), dmax, 0.5 / fs)
                    for direction in (1, -1):
                        sel = sorted((e for e in found if e[0] == direction), key=lambda e: e[1])
                        for _, z, t1, t2, amp, first in sel[:nmax]:
                            noise = float(noise_all[ia, (i1, i2)[first]]) / levels[first]
                            snr = 20.0 * math.log10(amp / noise) if noise > 0 else math.inf
                            theta = _wrap(ang + (0.0 if direction > 0 else math.pi))
                            for k, v in (
                                    ("pose", ip), ("arrangement", ia), ("direction", direction),
                                    ("range", z), ("amplitude", amp), ("t1", t1), ("t2", t2),
                                    ("snr_db", snr), ("x", gx), ("y", gy), ("theta", theta),
                                ):  # fmt: skip
                                cols[k].append(v)
    return EchoTable.from_columns(cols)


def _range(t: float, c: float, xr: float, yr: float, direction: int) -> float:
    """Bistatic range, m (DESIGN 7); nan when L < |y_R|."""
    length = c * t
    s = length * length - yr * yr
    if s < 0:
        return math.nan
    return 0.5 * (direction * xr + math.sqrt(s))


def _pair(
    ta: np.ndarray,
    aa: np.ndarray,
    tb: np.ndarray,
    ab: np.ndarray,
    c: float,
    r1: tuple[float, float],
    r2: tuple[float, float],
    dmax: float,
    dmin: float,
) -> list[tuple[int, float, float, float, float, int]]:
    """Pair R1 peaks (ta, aa) with R2 peaks (tb, ab).

    Candidates: ``dmin <= |t2 - t1| <= dmax``. Score: how far the later time is from
    the one a perpendicular reflector at the range given by the earlier time would
    produce. Greedy, lowest score first, each peak used once.
    Returns (direction, range, t1, t2, amplitude at first receiver, first receiver 0|1).
    """
    cands = []
    for i in range(ta.size):
        for j in range(tb.size):
            dt = tb[j] - ta[i]
            if not dmin <= abs(dt) <= dmax:
                continue
            if dt > 0:  # R1 first: forward
                z = _range(ta[i], c, r1[0], r1[1], 1)
                exp_other = math.hypot(2 * z - r2[0], r2[1]) / c
                score = abs(tb[j] - exp_other)
            else:
                z = _range(tb[j], c, r2[0], r2[1], -1)
                exp_other = math.hypot(2 * z + r1[0], r1[1]) / c
                score = abs(ta[i] - exp_other)
            if math.isnan(z) or z <= 0:
                continue
            cands.append((score, i, j, 1 if dt > 0 else -1, z))
    cands.sort()
    used_a: set[int] = set()
    used_b: set[int] = set()
    out = []
    for _, i, j, d, z in cands:
        if i in used_a or j in used_b:
            continue
        used_a.add(i)
        used_b.add(j)
        amp, first = (float(aa[i]), 0) if d > 0 else (float(ab[j]), 1)
        out.append((d, z, float(ta[i]), float(tb[j]), amp, first))
    return out
