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


NOISE_SHARE = 1e-3  # acceleration noise / acceleration RMS above which a log is filtered


def acceleration_noise(x: np.ndarray, dt: float) -> np.ndarray:
    """Per column, the noise the second difference of x carries, over the acceleration's RMS:
    the noise's standard deviation estimated from the fourth difference (white noise of
    sigma gives sigma sqrt(70); a smooth motion almost nothing), robustly (the median of its
    magnitude / 0.6745), times sqrt(6) / dt^2, the second difference's gain on white noise."""
    x = np.asarray(x, float)
    if x.shape[0] < 6:
        return np.full(x.shape[1], np.inf)
    sigma = np.median(np.abs(np.diff(x, 4, axis=0)), axis=0) / 0.6745 / np.sqrt(70.0)
    acc = np.diff(x, 2, axis=0) / dt**2
    rms = np.sqrt((acc**2).mean(axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(rms > 0, sigma * np.sqrt(6.0) / dt**2 / rms, np.inf)


def needs_filter(x: np.ndarray, dt: float) -> bool:
    """Whether differentiating x twice needs a low-pass first: its acceleration noise above
    NOISE_SHARE of the acceleration on any column. Measured on simulated 1 kHz logs of the
    asymmetric test robot: 1.0e-5 to 1.4e-5 without noise (the high-frequency part of the
    motion itself: the controller's response to the held commands), 1.2 with a 16384-count
    encoder. Filtering the first costs 0.06-0.2 % of the held-out drive (the filter smears
    the motion's own steps); not filtering the second leaves the estimate to noise."""
    return bool((acceleration_noise(x, dt) > NOISE_SHARE).any())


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
