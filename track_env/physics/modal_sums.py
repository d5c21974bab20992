"""Modal sums of the kernel: DST-I pairs by one FFT, mode folding, wheel mode shapes (numba).

See :mod:`kernel` for why these are the expensive products of every step.
"""

from __future__ import annotations

import numba
import numpy as np
import rocket_fft  # noqa: F401  (registers numpy.fft for numba)


@numba.njit(cache=True)
def _dst_pair(a, b, buf, out_a, out_b):
    """Type-I DSTs of two real vectors of equal length n through one complex FFT.

    DST_k(x) = Σ_{i=1}^{n} x_i sin(πki/(n+1)); with c = odd extension of (a + ib),
    FFT(c)_k = 2·DST_k(b) − 2i·DST_k(a).
    """
    n = a.shape[0]
    m = 2 * (n + 1)
    buf[0] = 0.0
    buf[n + 1] = 0.0
    for i in range(n):
        v = complex(a[i], b[i])
        buf[i + 1] = v
        buf[m - 1 - i] = -v
    c = np.fft.fft(buf)
    for k in range(n):
        out_a[k] = -0.5 * c[k + 1].imag
        out_b[k] = 0.5 * c[k + 1].real


@numba.njit(cache=True)
def _fold(q, index, sign, out):
    out[:] = 0.0
    for k in range(q.shape[0]):
        out[index[k]] += sign[k] * q[k]


@numba.njit(cache=True)
def _interp(x, values, dx):
    """Linear interpolation on a uniform grid starting at 0 (clamped at the ends)."""
    u = x / dx
    i = int(np.floor(u))
    if i < 0:
        return values[0]
    if i >= values.shape[0] - 1:
        return values[values.shape[0] - 1]
    w = u - i
    return (1.0 - w) * values[i] + w * values[i + 1]


@numba.njit(cache=True)
def _wheel_sines(x, length, out):
    """sin(kπx/l) for k = 1 … len(out) by the Chebyshev recurrence."""
    theta = np.pi * x / length
    s1 = np.sin(theta)
    two_c = 2.0 * np.cos(theta)
    out[0] = s1
    if out.shape[0] > 1:
        out[1] = two_c * s1
    for k in range(2, out.shape[0]):
        out[k] = two_c * out[k - 1] - out[k - 2]


@numba.njit(cache=True)
def _four_wheel_sines(x, length, out, q, dots):
    """out[j, k] = sin((k+1)πx_j/l) for the four wheels and dots[j] = Σ_k q_k out[j, k].

    Chebyshev recurrence; the four independent chains run interleaved so the CPU overlaps
    their latencies.
    """
    c0 = 2.0 * np.cos(np.pi * x[0] / length)
    c1 = 2.0 * np.cos(np.pi * x[1] / length)
    c2 = 2.0 * np.cos(np.pi * x[2] / length)
    c3 = 2.0 * np.cos(np.pi * x[3] / length)
    s0, s1 = np.sin(np.pi * x[0] / length), np.sin(np.pi * x[1] / length)
    s2, s3 = np.sin(np.pi * x[2] / length), np.sin(np.pi * x[3] / length)
    p0 = p1 = p2 = p3 = 0.0
    d0 = d1 = d2 = d3 = 0.0
    for k in range(q.shape[0]):
        qk = q[k]
        out[0, k] = s0
        out[1, k] = s1
        out[2, k] = s2
        out[3, k] = s3
        d0 += qk * s0
        d1 += qk * s1
        d2 += qk * s2
        d3 += qk * s3
        s0, p0 = c0 * s0 - p0, s0
        s1, p1 = c1 * s1 - p1, s1
        s2, p2 = c2 * s2 - p2, s2
        s3, p3 = c3 * s3 - p3, s3
    dots[0], dots[1], dots[2], dots[3] = d0, d1, d2, d3
