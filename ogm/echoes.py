"""Echo extraction, direction finding and bistatic ranging (paper 3.1, docs/mapping.md).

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
from collections.abc import Generator, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from gwcore.frames import beam_angles, sensor_to_world, wrap_angle
from gwcore.map_file import ECHO_DTYPES, ECHO_OPTIONAL_DTYPES

from .dataset import Dataset
from .errors import MappingInputError
from .matched import Template, _analytic_xcorr, analytic_xcorr, make_template, noise_power

if TYPE_CHECKING:
    from .baseband import BasebandPlan
from .params import MappingParams

__all__ = [
    "ECHO_COLUMNS",
    "Bands",
    "EchoExtractor",
    "EchoTable",
    "envelopes",
    "extract_echoes",
    "find_peaks_refined",
    "normalisation",
    "reference_level",
]

#: Columns of the echo table, in file order (the map format's, ``gwcore.map_file``).
ECHO_COLUMNS = tuple(ECHO_DTYPES)
#: Poses per block of A-scans read and processed at a time.
BLOCK_POSES = 16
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
    label : int8
        The echo's class (:mod:`ogm.echo_labels`); -1 = not classified (as extracted).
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
    label: np.ndarray = None  # type: ignore[assignment]  # filled by __post_init__

    def __post_init__(self) -> None:
        if self.label is None:
            object.__setattr__(self, "label", np.full(self.range.size, -1, dtype=np.int8))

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
        arrs = {c: np.asarray(cols[c], dtype=ECHO_DTYPES[c]) for c in ECHO_COLUMNS}
        for c, dt in ECHO_OPTIONAL_DTYPES.items():
            if c in cols:
                arrs[c] = np.asarray(cols[c], dtype=dt)
        n = {a.shape for a in arrs.values()}
        if len(n) != 1 or len(next(iter(n))) != 1:
            raise MappingInputError(f"echo table columns differ in shape: {sorted(n)}")
        return cls(**arrs)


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


def normalisation(ds: Dataset, p: MappingParams) -> str:
    """What the envelopes are normalised to (:func:`reference_level`): ``"value"``
    (``p.reference_value``), ``"reference"`` (the dataset's reference echo, a free edge's)
    or ``"direct"`` (each A-scan's direct signal). Amplitudes are re a free edge's echo
    in the first two cases."""
    if p.normalise_to == "value" or (p.reference_value is not None and p.normalise_to == "auto"):
        return "value"
    if p.normalise_to in ("auto", "reference") and ds.reference is not None:
        return "reference"
    return "direct"


def _bandpass_any(x: np.ndarray, fs: float, p: MappingParams, exact: bool) -> np.ndarray:
    """:func:`bandpass` (``exact``) or its frequency-domain form
    (:func:`ogm.baseband.bandpass_fft`, no SciPy)."""
    if exact:
        return bandpass(x, fs, p)
    from .baseband import bandpass_fft

    return bandpass_fft(x, fs, p.band_low, p.band_high, p.filter_order)


def reference_level(ds: Dataset, p: MappingParams, *, exact: bool = False) -> float | None:
    """Envelope peak that maps to 0 dB (processed-envelope units of ``ascan``: the
    envelope of the band-passed A-scan correlated with the excitation), or None for
    per-A-scan normalisation to the direct signal.

    ``p.reference_value`` when ``normalise_to`` is ``"value"`` (or ``"auto"`` with a value
    given), else the envelope peak of the dataset's ``reference`` A-scan (``"auto"`` or
    ``"reference"``), band-passed in the frequency domain (:func:`ogm.baseband.
    bandpass_fft`) or, with ``exact``, by :func:`bandpass` (the full-rate reference).

    Raises
    ------
    MappingInputError
        The reference A-scan is all zero, or ``normalise_to="reference"`` and the file
        has none.
    """
    source = normalisation(ds, p)
    if source == "value":
        return float(p.reference_value)  # type: ignore[arg-type]
    if source == "reference":
        assert ds.reference is not None
        ref = _bandpass_any(ds.reference, ds.sample_rate, p, exact)
        (z,) = _analytic_xcorr(ref, [ds.excitation], None, numpy_fft=not exact)
        peak = float(np.abs(z).max())
        if not peak > 0:
            raise MappingInputError(f"{ds.path}: the 'reference' A-scan is all zero")
        return peak
    if p.normalise_to == "reference":
        raise MappingInputError(
            f"{ds.path}: normalise_to='reference' but the file has no 'reference' variable"
        )
    return None


#: The former private name of :func:`reference_level` (eval/signal_plots.py uses it).


def _template(ds: Dataset, p: MappingParams, exact: bool = False) -> Template | None:
    """The template of the two-echo fit (the dataset's reference echo, band-passed as in
    :func:`reference_level`), when ``p.resolve_overlaps`` and the file has a reference."""
    if not p.resolve_overlaps or ds.reference is None:
        return None
    assert p.group_velocity is not None
    ref = _bandpass_any(ds.reference, ds.sample_rate, p, exact)
    if not np.abs(ref).max() > 0:
        raise MappingInputError(f"{ds.path}: the 'reference' A-scan is all zero")
    d_ref = float(ds.attrs.get("reference_distance", 1.0))
    return make_template(ref, 2.0 * d_ref / p.group_velocity, numpy_fft=not exact)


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


@dataclass(frozen=True)
class _Setup:
    """The per-dataset constants of one extraction (from :func:`_setup`).

    Attributes
    ----------
    receivers : (int, int)
        Receiver indices (file order) of R1, the larger sensor-frame x, and R2.
    r1, r2 : (float, float)
        m, sensor-frame offsets of R1 and R2 from the generator.
    c : float
        m/s, group velocity.
    fs : float
        Hz, sample rate.
    t0 : float
        s, time of sample 0.
    dmax : float
        s, largest inter-receiver delay of one echo, ``|R1 - R2| / c`` plus
        ``pair_tolerance``.
    start : int
        First sample searched for peaks (after the dead zone and the direct signal).
    distance : int
        Samples, smallest spacing of two peaks on one receiver.
    direct : ((int, int), (int, int))
        Sample windows ``[lo, hi)`` of the direct signal at R1 and R2 (its arrival
        plus or minus one burst).
    reference : float or None
        Envelope level that maps to 1 (:func:`reference_level`); None: each A-scan is
        normalised to its own direct signal.
    template : Template or None
        The two-echo fit's template (:func:`_template`), None without the fit.
    threshold : float
        Detection threshold on the normalised envelope (1 = the reference level).
    per_direction : int
        Most echoes kept per (pose, arrangement, direction).
    two_sided : bool
        Read a peak both receivers hear at once as one echo on each side
        (:func:`_two_sided`).
    plan : BasebandPlan or None
        The baseband transform (:mod:`ogm.baseband`); None on the full-rate path.
    """

    receivers: tuple[int, int]
    r1: tuple[float, float]
    r2: tuple[float, float]
    c: float
    fs: float
    t0: float
    dmax: float
    start: int
    distance: int
    direct: tuple[tuple[int, int], tuple[int, int]]
    reference: float | None
    template: Template | None
    threshold: float
    per_direction: int
    two_sided: bool = False
    plan: BasebandPlan | None = None


def _receiver_pair(ds: Dataset) -> tuple[tuple[int, int], np.ndarray]:
    """Indices of R1 and R2 (R1: the larger sensor-frame x, so it hears forward echoes
    first) and the receiver offsets from the generator, (2, 2) m, file order.

    Raises
    ------
    MappingInputError
        Not two receivers, or both at the same sensor-frame x.
    """
    rx = ds.receiver_offset - ds.generator_offset
    if rx.shape[0] != 2:
        raise MappingInputError(f"{ds.path}: need exactly 2 receivers, found {rx.shape[0]}")
    if rx[0, 0] == rx[1, 0]:
        raise MappingInputError(
            f"{ds.path}: receivers share sensor-frame x = {rx[0, 0]} m; the side of an echo "
            "cannot be told"
        )
    return ((0, 1) if rx[0, 0] > rx[1, 0] else (1, 0)), rx


def _window(t: float, half: float, t0: float, fs: float) -> tuple[int, int]:
    """Sample window ``[lo, hi)`` of the times ``t - half .. t + half`` (s), clipped at
    sample 0; ``t0`` s, the time of sample 0, ``fs`` Hz."""
    return max(0, int((t - half - t0) * fs)), int((t + half - t0) * fs) + 1


def _setup(ds: Dataset, p: MappingParams, exact: bool = True) -> _Setup:
    """The constants of an extraction: receiver geometry, gates, normalisation and
    template (``p`` resolved, :meth:`MappingParams.resolved`) and, unless ``exact``, the
    baseband transform.

    Raises
    ------
    MappingInputError
        As :func:`_receiver_pair` and :func:`reference_level`, or the direct signal lies
        in the dead zone with no reference level to normalise to.
    """
    assert p.group_velocity is not None and p.dead_zone is not None
    assert p.min_separation is not None
    c, fs, t0 = p.group_velocity, ds.sample_rate, float(ds.time[0])
    (i1, i2), rx = _receiver_pair(ds)
    (x1, y1), (x2, y2) = rx[i1], rx[i2]
    burst = ds.excitation.size / fs  # s
    t_direct = np.hypot(rx[:, 0], rx[:, 1]) / c  # s, per receiver
    gate_t = max(p.dead_zone, float(t_direct.max()) + burst)
    direct = (_window(t_direct[i1], burst, t0, fs), _window(t_direct[i2], burst, t0, fs))
    ref = reference_level(ds, p, exact=exact)
    tpl = _template(ds, p, exact)
    plan = None
    if not exact:
        from .baseband import make_plan

        plan = make_plan(
            int(ds.ascan.shape[-1]), fs, ds.excitation, (p.band_low, p.band_high, p.filter_order),
            None if tpl is None else (tpl.wave, tpl.shift(fs)),
        )  # fmt: skip
    if ref is None and p.dead_zone >= float(t_direct.min()) + burst:
        raise MappingInputError(
            f"{ds.path}: the direct signal lies in the dead zone ({p.dead_zone} s) and the "
            "file has no 'reference'; give reference_value"
        )
    return _Setup(
        receivers=(i1, i2),
        r1=(x1, y1),
        r2=(x2, y2),
        c=c,
        fs=fs,
        t0=t0,
        dmax=float(np.hypot(x1 - x2, y1 - y2)) / c + p.pair_tolerance,
        start=max(0, int(math.ceil((gate_t - t0) * fs))),
        distance=int(round(p.min_separation * fs)),
        direct=direct,
        reference=ref,
        template=tpl,
        threshold=p.threshold,
        per_direction=p.echoes_per_direction,
        two_sided=bool(p.two_sided),
        plan=plan,
    )


@dataclass(frozen=True)
class _Beam:
    """The processed A-scans of one (pose, arrangement), receivers in file order.

    ``env`` is in processed-envelope units (:func:`reference_level`); ``normalised``,
    with one reference level, is ``env`` divided by it (None otherwise); ``noise`` the
    robust noise RMS of ``env`` per receiver, same units; ``mf`` and ``mf_noise`` the
    matched-filter output and its noise power (:func:`ogm.matched.noise_power`), with a
    template only.
    """

    pose: int
    arrangement: int
    env: np.ndarray  # (R, T)
    normalised: np.ndarray | None  # (R, T)
    noise: np.ndarray  # (R,)
    mf: np.ndarray | None  # (R, T) complex
    mf_noise: np.ndarray | None  # (R,)


@dataclass(frozen=True)
class _Block:
    """The processed A-scans of consecutive poses ``first, first + 1, ...``; arrays
    (k, A, R, T) or (k, A, R), as the fields of :class:`_Beam`."""

    first: int
    env: np.ndarray
    normalised: np.ndarray | None
    noise: np.ndarray
    mf: np.ndarray | None
    mf_noise: np.ndarray | None

    def beams(self) -> Iterator[_Beam]:
        """The block's beams, by pose then arrangement."""
        for j, ia in itertools.product(range(self.env.shape[0]), range(self.env.shape[1])):
            yield _Beam(
                pose=self.first + j,
                arrangement=ia,
                env=self.env[j, ia],
                normalised=None if self.normalised is None else self.normalised[j, ia],
                noise=self.noise[j, ia],
                mf=None if self.mf is None else self.mf[j, ia],
                mf_noise=None if self.mf_noise is None else self.mf_noise[j, ia],
            )


class _InOrder:
    """The items of an iterator handed to jobs on any thread in job order: job k waits
    until k items have been read, then reads item k."""

    def __init__(self, items: Iterator[tuple[int, np.ndarray]]) -> None:
        self._items = items
        self._reads = 0
        self._turn = threading.Condition()

    def read(self, k: int) -> tuple[int, np.ndarray] | None:
        """Item ``k`` (None past the last)."""
        with self._turn:
            self._turn.wait_for(lambda: self._reads == k)
            item = next(self._items, None)
            self._reads += 1
            self._turn.notify_all()
        return item


def _read_and_process(
    reader: _InOrder, k: int, ds: Dataset, p: MappingParams, s: _Setup
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None] | None:
    """Block ``k`` of the A-scans read (in job order) and processed: first pose index,
    envelopes, the real part of the excitation correlation, the matched-filter output
    and, with one reference level, the normalised envelopes (:func:`_process_chunk`);
    None past the last block."""
    item = reader.read(k)
    if item is None:
        return None
    env, zr, mf = _process_chunk(item[1], ds.excitation, s.fs, p, s.template)
    # with one reference level, every envelope normalised here (the same quotients)
    return item[0], env, zr, mf, None if s.reference is None else env / s.reference


def _noise_rms(zr: np.ndarray) -> np.ndarray:
    """Robust RMS of the noise envelope from the real part ``zr`` of an analytic
    correlation (last axis time), ``sqrt(2) * 1.4826 * median(|zr|)``, units of ``zr``."""
    med = np.median(np.abs(zr), axis=-1, overwrite_input=True)
    return math.sqrt(2.0) * 1.4826 * med


def _blocks(ds: Dataset, p: MappingParams, s: _Setup) -> Generator[_Block, None, None]:
    """The processed blocks of A-scans (``BLOCK_POSES`` poses each), in pose order.

    ``PREFETCH`` worker threads read and process the next blocks (FFTs and compiled
    loops, which release the GIL) while the caller picks, splits and pairs the peaks of
    the current one. Job k reads block k and its result is used k-th, and every block
    is processed alone and the same way, so the result does not depend on the threads.
    The noise estimates are computed here, on the caller's thread, beside the workers'
    FFTs (``np.median`` releases the GIL). On the way out (close the generator, e.g.
    with :func:`contextlib.closing`) the pool is shut down first, then the file closed,
    also after an error.
    """
    chunks = ds.ascan.iter_chunks(BLOCK_POSES)
    reader = _InOrder(chunks)
    jobs = itertools.count()
    with contextlib.closing(chunks), ThreadPoolExecutor(max_workers=PREFETCH) as pool:
        pending = deque(
            pool.submit(_read_and_process, reader, next(jobs), ds, p, s) for _ in range(PREFETCH)
        )
        while (done := pending.popleft().result()) is not None:
            pending.append(pool.submit(_read_and_process, reader, next(jobs), ds, p, s))
            first, env, zr, mf, normalised = done
            mf_noise = None if mf is None or s.template is None else noise_power(mf, s.template)
            yield _Block(first, env, normalised, _noise_rms(zr), mf, mf_noise)


def _levels(ds: Dataset, s: _Setup, beam: _Beam) -> tuple[float, float]:
    """Envelope levels that map to 1 at R1 and R2 (processed-envelope units): the
    reference level, or else each receiver's direct-signal peak.

    Raises
    ------
    MappingInputError
        No direct signal (an all-zero window) to normalise to.
    """
    if s.reference is not None:
        return s.reference, s.reference
    levels = []
    for ir, (lo, hi) in zip(s.receivers, s.direct, strict=True):
        lev = float(beam.env[ir, lo:hi].max()) if hi > lo else 0.0
        if not lev > 0:
            raise MappingInputError(
                f"{ds.path}: pose {beam.pose} arrangement {beam.arrangement}: no direct "
                "signal to normalise to; give reference_value"
            )
        levels.append(lev)
    return levels[0], levels[1]


_Peaks = tuple[np.ndarray, np.ndarray]  # times s, normalised envelope peaks


def _peaks(s: _Setup, beam: _Beam, levels: tuple[float, float]) -> tuple[_Peaks, _Peaks]:
    """Refined envelope peaks (:func:`find_peaks_refined`) of R1 and R2 on the
    envelopes normalised to ``levels``: times s, amplitudes (1 = the level)."""

    def of(ir: int, level: float) -> _Peaks:
        env = beam.env[ir] / level if beam.normalised is None else beam.normalised[ir]
        return find_peaks_refined(
            env, s.t0, s.fs, height=s.threshold, distance=s.distance, start=s.start
        )

    (i1, i2), (lev1, lev2) = s.receivers, levels
    return of(i1, lev1), of(i2, lev2)


def _first_arrivals(s: _Setup, beam: _Beam, peaks: tuple[_Peaks, _Peaks]) -> tuple[_Peaks, _Peaks]:
    """The peaks of R1 and R2 with merged pairs replaced by their first arrival where
    both receivers agree (:func:`_split`, :func:`_agree`); times s."""
    assert s.template is not None and beam.mf is not None and beam.mf_noise is not None
    split = tuple(
        _split(beam.mf[ir], s.template, float(beam.mf_noise[ir]), t, a, s.t0, s.fs, s.threshold)
        for ir, (t, a) in zip(s.receivers, peaks, strict=True)
    )
    return _agree(split[0], peaks[0], split[1], peaks[1], s.dmax)


#: A detected echo before its world position, the columns _ROW_COLUMNS: pose,
#: arrangement, direction, range (m), amplitude (1 = reference), t1 and t2 (s), snr_db (dB).
_Row = tuple[int, int, int, float, float, float, float, float]
_ROW_COLUMNS = ECHO_COLUMNS[:8]


def _rows(
    s: _Setup,
    beam: _Beam,
    found: list[tuple[int, float, float, float, float, int]],
    levels: tuple[float, float],
) -> list[_Row]:
    """The rows of one beam's paired echoes (:func:`_pair`): forward first, each side
    by range (m) and cut to ``per_direction``; the SNR (dB) from the noise RMS of the
    receiver that heard the echo first."""
    return _rows_of(s, beam.pose, beam.arrangement, beam.noise, found, levels)


def _rows_of(
    s: _Setup,
    pose: int,
    arrangement: int,
    noise_rms: np.ndarray,
    found: list[tuple[int, float, float, float, float, int]],
    levels: tuple[float, float],
) -> list[_Row]:
    """:func:`_rows` of a beam given by its pose, arrangement and noise RMS per receiver
    (processed-envelope units)."""
    rows: list[_Row] = []
    for direction in (1, -1):
        sel = sorted((e for e in found if e[0] == direction), key=lambda e: e[1])
        for _, z, t1, t2, amp, first in sel[: s.per_direction]:
            noise = float(noise_rms[s.receivers[first]]) / levels[first]
            snr = 20.0 * math.log10(amp / noise) if noise > 0 else math.inf
            rows.append((pose, arrangement, direction, z, amp, t1, t2, snr))
    return rows


def _beam_rows(ds: Dataset, s: _Setup, beam: _Beam) -> list[_Row]:
    """The echoes of one (pose, arrangement): normalise, find the peaks of both
    receivers, split merged pairs, pair the receivers into a direction and a range."""
    levels = _levels(ds, s, beam)
    (ta, aa), (tb, ab) = _peaks(s, beam, levels)
    ta0, tb0 = ta, tb
    if s.template is not None:
        (ta, aa), (tb, ab) = _first_arrivals(s, beam, ((ta, aa), (tb, ab)))
    split = (~np.isin(ta, ta0), ~np.isin(tb, tb0))
    found = _pair(ta, aa, tb, ab, s.c, s.r1, s.r2, s.dmax, 0.5 / s.fs,
                  two_sided=s.two_sided, split=split)  # fmt: skip
    return _rows(s, beam, found, levels)


def _echo_table(
    ds: Dataset, rows: list[_Row], poses: np.ndarray | None = None, first: int = 0
) -> EchoTable:
    """The echo table of the rows, with the generator's world position (m) and the
    beam's world direction (rad, + pi backward, wrapped to (-pi, pi]) of each; the pose
    of row pose ``k`` is ``poses[k - first]`` (default ``ds.pose``)."""
    cols = [list(c) for c in zip(*rows, strict=True)] if rows else [[] for _ in _ROW_COLUMNS]
    table: dict[str, Any] = dict(zip(_ROW_COLUMNS, cols, strict=True))
    pose = np.asarray(table["pose"], dtype=np.intp)
    arr = np.asarray(table["arrangement"], dtype=np.intp)
    back = np.asarray(table["direction"], dtype=np.int64) < 0
    where = ds.pose if poses is None else np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    at = pose - (0 if poses is None else first)
    gen = sensor_to_world(where, ds.arrangement, ds.generator_offset)[at, arr]
    beam = beam_angles(where, ds.arrangement)[at, arr]
    table["x"], table["y"] = gen[:, 0], gen[:, 1]
    table["theta"] = wrap_angle(beam + np.where(back, math.pi, 0.0))
    return EchoTable.from_columns(table)


def extract_echoes(
    ds: Dataset, params: MappingParams | None = None, *, exact: bool = False
) -> EchoTable:
    """Echoes of every A-scan of a dataset.

    Parameters
    ----------
    ds : Dataset
        From :func:`ogm.read_dataset`. Needs exactly two receivers.
    params : MappingParams, optional
        Defaults: :meth:`MappingParams.from_dataset`.
    exact : bool
        False (default): at a complex baseband (:class:`EchoExtractor`,
        :mod:`ogm.baseband`). True: the full-rate reference, every step on every sample
        (the recursive band-pass, full-length inverse FFTs, the peak search of
        ``scipy.signal.find_peaks``); several times slower, the same echoes within
        rounding of the baseband's differences (docs/mapping.md, "Echo extraction at
        baseband").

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
    rows: list[_Row] = []
    if exact:
        s = _setup(ds, p)
        with contextlib.closing(_blocks(ds, p, s)) as blocks:
            for block in blocks:
                for beam in block.beams():
                    rows.extend(_beam_rows(ds, s, beam))
        return _echo_table(ds, rows)
    ex = EchoExtractor(ds, p)
    with contextlib.closing(_baseband_blocks(ds, ex)) as blocks:
        for first, bands in blocks:
            rows.extend(ex.rows(bands, first))
    return _echo_table(ds, rows)


@dataclass(frozen=True)
class Bands:
    """The baseband of a block of A-scans (:meth:`EchoExtractor.transform`): arrays
    (k, A, R, M) complex128 of the excitation correlation (``exc``) and the matched
    filter (``mf``, None without a template), and per A-scan (k, A, R) the robust noise
    RMS of the correlation (``noise``, processed-envelope units) and the matched filter's
    noise power (``mf_noise``, None without a template)."""

    exc: np.ndarray
    mf: np.ndarray | None
    noise: np.ndarray
    mf_noise: np.ndarray | None

    @property
    def poses(self) -> int:
        return int(self.exc.shape[0])


class EchoExtractor:
    """Echo extraction a block of poses at a time, at a complex baseband.

    What :func:`extract_echoes` runs over a dataset's blocks, for a caller that gets
    A-scans a pose at a time (an online mapper)::

        ex = EchoExtractor(ds, params)   # the header: geometry, excitation, reference
        table = ex.extract(ascans, first_pose=k, poses=believed)  # ascans (k, A, R, T)

    Only the header of ``ds`` is read (receiver geometry, time axis, excitation,
    reference), never its A-scans or truth. :meth:`extract` is :meth:`transform` (one FFT
    per A-scan, NumPy; safe to run on a worker thread) then :meth:`rows` (the peaks, the
    two-echo fit and the pairing, compiled). Each block is processed alone, so the echoes
    of a pose do not depend on how the poses are grouped into blocks.

    Raises
    ------
    MappingInputError
        As :func:`extract_echoes`.
    """

    def __init__(self, ds: Dataset, params: MappingParams | None = None) -> None:
        self.ds = ds
        self.params = (params or MappingParams.from_dataset(ds)).resolved(ds)
        self.setup = _setup(ds, self.params, exact=False)

    def transform(self, ascans: np.ndarray) -> Bands:
        """The baseband of A-scans ``(k, A, R, T)`` (float, T the dataset's samples)."""
        from .baseband import analytic_band

        s = self.setup
        plan = s.plan
        assert plan is not None
        a = np.asarray(ascans)
        if a.ndim != 4 or a.shape[1:] != tuple(self.ds.ascan.shape[1:]):
            raise MappingInputError(
                f"A-scans of shape {a.shape}; expected (poses, "
                f"{', '.join(str(v) for v in self.ds.ascan.shape[1:])})"
            )
        lead = a.shape[:-1]
        exc_rows, mf_rows = [], []
        flat = a.reshape(-1, a.shape[-1])
        for i in range(0, flat.shape[0], _FFT_ROWS):  # bounded temporaries
            e, m = analytic_band(plan, flat[i : i + _FFT_ROWS])
            exc_rows.append(e)
            if m is not None:
                mf_rows.append(m)
        exc = np.concatenate(exc_rows).reshape(*lead, plan.m)
        mf = np.concatenate(mf_rows).reshape(*lead, plan.m) if mf_rows else None
        used = -(-plan.n_t // plan.decimation)  # baseband samples within the record
        zr = np.abs((exc[..., :used] * plan.phase[: used * plan.decimation : plan.decimation]).real)
        noise = math.sqrt(2.0) * 1.4826 * np.median(zr, axis=-1, overwrite_input=True)
        mf_noise = None
        if mf is not None and s.template is not None:
            p2 = np.abs(mf[..., :used]) ** 2
            med = np.median(p2, axis=-1, overwrite_input=True)
            mf_noise = np.asarray(med / (2.0 * math.log(2.0) * s.template.energy))
        return Bands(exc=exc, mf=mf, noise=noise, mf_noise=mf_noise)

    def rows(self, bands: Bands, first_pose: int = 0) -> list[_Row]:
        """The echo rows (the table's first columns) of a transformed block whose first
        pose is ``first_pose``."""
        out: list[_Row] = []
        for j, ia in itertools.product(range(bands.poses), range(bands.exc.shape[1])):
            out.extend(self._beam(bands, j, ia, first_pose + j))
        return out

    def extract(
        self, ascans: np.ndarray, first_pose: int = 0, poses: np.ndarray | None = None
    ) -> EchoTable:
        """The echo table of A-scans ``(k, A, R, T)`` of poses ``first_pose ..
        first_pose + k - 1``; ``poses`` (k, 3) the believed poses (m, m, rad) that place
        them (default the dataset's)."""
        rows = self.rows(self.transform(ascans), first_pose)
        return _echo_table(self.ds, rows, poses, first_pose)

    def _beam(self, bands: Bands, j: int, ia: int, pose: int) -> list[_Row]:
        from ._baseband_kernel import baseband_peaks, window_max

        s = self.setup
        plan = s.plan
        assert plan is not None
        exc = bands.exc[j, ia]
        if s.reference is not None:
            levels = (s.reference, s.reference)
        else:
            lv = []
            for ir, (lo, hi) in zip(s.receivers, s.direct, strict=True):
                hi = min(hi, plan.n_t)
                lev = window_max(exc[ir], plan.taps, plan.decimation, lo, hi) if hi > lo else 0.0
                if not lev > 0:
                    raise MappingInputError(
                        f"{self.ds.path}: pose {pose} arrangement {ia}: no direct signal to "
                        "normalise to; give reference_value"
                    )
                lv.append(float(lev))
            levels = (lv[0], lv[1])
        peaks = []
        for ir, level in zip(s.receivers, levels, strict=True):
            idx, amp = baseband_peaks(
                exc[ir], plan.taps, plan.decimation, plan.n_t, level, s.start, s.threshold,
                max(1, s.distance),
            )  # fmt: skip
            peaks.append((s.t0 + idx / s.fs, amp))
        (ta, aa), (tb, ab) = peaks
        ta0, tb0 = ta, tb
        if s.template is not None:
            assert bands.mf is not None and bands.mf_noise is not None
            mf, mfn = bands.mf[j, ia], bands.mf_noise[j, ia]
            split = tuple(
                self._split(mf[ir], float(mfn[ir]), t, a)
                for ir, (t, a) in zip(s.receivers, peaks, strict=True)
            )
            (ta, aa), (tb, ab) = _agree(split[0], peaks[0], split[1], peaks[1], s.dmax)
        was_split = (~np.isin(ta, ta0), ~np.isin(tb, tb0))
        found = _pair(ta, aa, tb, ab, s.c, s.r1, s.r2, s.dmax, 0.5 / s.fs,
                      two_sided=s.two_sided, split=was_split)  # fmt: skip
        return _rows_of(s, pose, ia, bands.noise[j, ia], found, levels)

    def _split(
        self, q: np.ndarray, sigma2: float, t: np.ndarray, amp: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:func:`_split` on the matched filter's baseband ``q``."""
        if not t.size:
            return t, amp
        from ._baseband_kernel import baseband_split_peaks
        from .matched import K_NOISE, K_REL, SCREEN

        s, tpl, plan = self.setup, self.setup.template, self.setup.plan
        assert tpl is not None and plan is not None
        t_first = tpl.arrival(0.0, s.t0, s.fs)
        idx = np.ascontiguousarray((np.asarray(t) - t_first) * s.fs, dtype=np.float64)
        lo_sep, hi_sep, step = tpl.grid
        split, res = baseband_split_peaks(
            q, plan.taps, plan.phase, plan.decimation, plan.n_t, tpl.rho, tpl.width, lo_sep,
            hi_sep, step, idx, s.threshold, sigma2, K_NOISE, K_REL, SCREEN,
        )  # fmt: skip
        ts = np.array(t, dtype=np.float64)
        amps = np.array(amp, dtype=np.float64)
        if split.any():
            ts[split] = tpl.arrival(res[split, 0], s.t0, s.fs)
            amps[split] = res[split, 1]
        return ts, amps


#: A-scans transformed together by EchoExtractor.transform (bounds its temporaries).
_FFT_ROWS = 32


def _baseband_blocks(ds: Dataset, ex: EchoExtractor) -> Generator[tuple[int, Bands], None, None]:
    """The dataset's blocks of ``BLOCK_POSES`` poses, transformed (:meth:`EchoExtractor.
    transform`), in pose order: ``PREFETCH`` worker threads read and transform the next
    blocks while the caller picks the peaks of the current one (as :func:`_blocks`; every
    block is processed alone, so the result does not depend on the threads)."""
    chunks = ds.ascan.iter_chunks(BLOCK_POSES)
    reader = _InOrder(chunks)
    jobs = itertools.count()

    def job(k: int) -> tuple[int, Bands] | None:
        item = reader.read(k)
        return None if item is None else (item[0], ex.transform(item[1]))

    with contextlib.closing(chunks), ThreadPoolExecutor(max_workers=PREFETCH) as pool:
        pending = deque(pool.submit(job, next(jobs)) for _ in range(PREFETCH))
        while (done := pending.popleft().result()) is not None:
            pending.append(pool.submit(job, next(jobs)))
            yield done


def _range(t: float, c: float, xr: float, yr: float, direction: int) -> float:
    """Bistatic range, m (docs/mapping.md); nan when L < |y_R|."""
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
    *,
    two_sided: bool = False,
    split: tuple[np.ndarray, np.ndarray] | None = None,
) -> list[tuple[int, float, float, float, float, int]]:
    """Pair R1 peaks (ta, aa) with R2 peaks (tb, ab).

    Candidates: ``dmin <= |t2 - t1| <= dmax``. Score: how far the later time is from
    the one a perpendicular reflector at the range given by the earlier time would
    produce. Greedy, lowest score first, each peak used once. With ``two_sided``, the
    peaks left over are then paired by :func:`_two_sided` (``split``: which peaks of R1
    and R2 are the first arrival of a split pair, :func:`_first_arrivals`).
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
    if two_sided:
        if split is None:
            split = (np.zeros(ta.size, dtype=bool), np.zeros(tb.size, dtype=bool))
        out.extend(_two_sided(ta, aa, tb, ab, c, r1, r2, used_a, used_b, out, split))
    return out


def _two_sided(
    ta: np.ndarray,
    aa: np.ndarray,
    tb: np.ndarray,
    ab: np.ndarray,
    c: float,
    r1: tuple[float, float],
    r2: tuple[float, float],
    used_a: set[int],
    used_b: set[int],
    paired: list[tuple[int, float, float, float, float, int]],
    split: tuple[np.ndarray, np.ndarray],
) -> list[tuple[int, float, float, float, float, int]]:
    """Peaks of R1 and R2 left unpaired that arrive together (``|t2 - t1|`` below a
    quarter of ``|x_R1 - x_R2| / c``): one echo on each side at the same range.

    One reflector inside the beam (``|angle| <= beta < 90 deg``) reaches the nearer
    receiver at least ``|x_R1 - x_R2| cos(beta) / c`` earlier (15 us for receivers
    5 cm apart), so simultaneous peaks are the sum of a forward and a backward echo of
    equal range (a robot midway between two parallel edges), whose mixtures at R1 and
    R2 are mirror images. Unsplit, each receiver's peak is the mixture's, and the
    range follows from the mean time with the receivers' mid-point offset (their x
    offsets average out), and each side's amplitude is half the mixture's; split on
    both receivers (:func:`_first_arrivals` kept the
    first arrival of each), R1's peak is the forward echo and R2's the backward one,
    each ranged with its own receiver's offset. Peaks within twice
    the receivers' delay of a ``paired`` echo are left alone: there the two-echo fit
    has already split the mixture into its sides (what is left is one of its
    components, not the mixture). Returns rows as :func:`_pair` (each peak used once;
    ``used_a``/``used_b`` are updated)."""
    sym = 0.25 * abs(r1[0] - r2[0]) / c
    near = 2.0 * abs(r1[0] - r2[0]) / c
    taken = np.array([t for row in paired for t in (row[2], row[3])], dtype=np.float64)
    xm, ym = 0.5 * (r1[0] + r2[0]), 0.5 * (r1[1] + r2[1])
    out = []
    cands = sorted(
        (abs(tb[j] - ta[i]), i, j)
        for i in range(ta.size)
        if i not in used_a
        for j in range(tb.size)
        if j not in used_b
        and abs(tb[j] - ta[i]) < sym
        and not np.any(np.abs(taken - 0.5 * (ta[i] + tb[j])) < near)
    )
    for _, i, j in cands:
        if i in used_a or j in used_b:
            continue
        used_a.add(i)
        used_b.add(j)
        tm = 0.5 * (float(ta[i]) + float(tb[j]))
        both_split = bool(split[0][i] and split[1][j])
        for d, amp, first in ((1, float(aa[i]), 0), (-1, float(ab[j]), 1)):
            if both_split:
                t_own, (x_own, y_own) = (float(ta[i]), r1) if d > 0 else (float(tb[j]), r2)
                z = _range(t_own, c, x_own, y_own, d)
            else:  # the mixture's peak: each side's share is about half of it
                z = _range(tm, c, xm, ym, d)
                amp *= 0.5
            if not math.isnan(z) and z > 0:
                out.append((d, z, float(ta[i]), float(tb[j]), amp, first))
    return out
