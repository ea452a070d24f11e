"""Zero-phase low-pass filtering and differentiation of sampled signals.

The filter is a windowed-sinc FIR (Blackman window) applied forwards as a symmetric kernel,
so it has no phase: a symmetric kernel neither delays nor advances. Its passband is flat to
about 1e-6 well below the cut-off, so a smooth motion passes unchanged (a filter with a
rounded passband, such as a Gaussian or a low-order Butterworth, would bend the products the
dynamics makes of the motion). Its transition band is `transition` x the cut-off wide, its
stopband attenuated by about 74 dB. The first and last half-kernels of the log, where the
kernel reaches past the data, are dropped.

Velocities and accelerations are central differences of the filtered angles, second order
in the sample interval; the drive held between rows is weighted as the second difference
weights the acceleration (`held_at_samples`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_CUTOFF_HZ = 20.0
TRANSITION = 0.5  # transition band width / cut-off


@dataclass(frozen=True)
class LowPass:
    cutoff_hz: float
    rate_hz: float

    @property
    def kernel(self) -> np.ndarray:
        """The FIR taps (odd length, unit DC gain)."""
        fc = self.cutoff_hz / self.rate_hz  # cycles per sample
        width = TRANSITION * fc
        taps = int(np.ceil(5.5 / width)) | 1  # Blackman: transition ~ 5.5 / taps
        n = np.arange(taps) - taps // 2
        edge = fc + width / 2  # the cut-off at the transition's middle
        h = 2 * edge * np.sinc(2 * edge * n) * np.blackman(taps)
        return h / h.sum()

    @property
    def margin(self) -> int:
        """Samples lost at each end (half the kernel)."""
        return self.kernel.size // 2

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The filtered columns of x (N, k), N - 2 margin rows (the valid part)."""
        h = self.kernel
        x = np.asarray(x, float)
        if x.shape[0] < h.size:
            raise ValueError("the signal is shorter than the filter")
        return np.column_stack([np.convolve(x[:, j], h, mode="valid") for j in range(x.shape[1])])


def derivatives(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, dx, ddx) at the inner samples 1 .. N - 2 by central differences (second order in
    dt). A five-point stencil (fourth order), paired with its own weights of the held
    drives, was measured worse on a log without noise (1.4e-4 against 1e-5 on the base
    parameters): the drive's steps at every row break the smoothness it relies on."""
    x = np.asarray(x, float)
    dx = (x[2:] - x[:-2]) / (2 * dt)
    ddx = (x[2:] - 2 * x[1:-1] + x[:-2]) / dt**2
    return x[1:-1], dx, ddx


def held_at_samples(d: np.ndarray) -> np.ndarray:
    """The drive that the central second difference at sample k sees, of drives held from
    each row to the next (d_j over [t_j, t_j+1)): the difference averages the acceleration
    over [t_k-1, t_k+1] with a hat, which weighs the two drives beside t_k a half each; at
    the samples 1 .. N - 2."""
    d = np.asarray(d, float)
    return 0.5 * (d[:-2] + d[1:-1])
