"""Mesh stiffness as a Fourier series of the mesh phase: the one type every stiffness source
ends as (ISO 6336 with the GVSB shape, the potential energy method, the FE LTCA, a case's own
series), for the lumped models and beside the FE results.

    k(phi) = k_m + sum_n [A_n cos(n phi) + B_n sin(n phi)],   phi = int_0^t omega_mesh dt,

phi being the mesh phase in radians (2 pi per mesh cycle). The stiffness is the one along the
*normal* to the teeth in the plane of action (the direction of lambda in
:mod:`nlrom.lumped.model`), in N/m.

[Backside-6DOF] writes the series as ``k_m + sum k_a_n sin(n z_1 omega_m t + phi_n)``; with
``omega_m = z_1 Omega_p`` already the mesh frequency, the factor z_1 would count the teeth
twice. nlrom reads it as ``sin(n phi + phi_n)`` (n-th mesh harmonic), so
``A_n = k_a_n sin(phi_n)`` and ``B_n = k_a_n cos(phi_n)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nlrom.errors import NlromInputError

#: harmonics kept from a shape given in closed form (GVSB) or sampled (PEM)
DEFAULT_HARMONICS = 10


@dataclass(frozen=True)
class MeshStiffness:
    """k(phi) = mean + sum_n cos_coefficients[n-1] cos(n phi) + sin_coefficients[n-1] sin(n phi).

    Units N/m, normal direction; ``source`` says where it came from."""

    mean: float
    cos_coefficients: tuple[float, ...] = ()
    sin_coefficients: tuple[float, ...] = ()
    source: str = ""

    def __post_init__(self):
        if len(self.cos_coefficients) != len(self.sin_coefficients):
            raise ValueError("cos_coefficients and sin_coefficients must have the same length")

    @property
    def harmonics(self) -> int:
        return len(self.cos_coefficients)

    @property
    def harmonic_amplitudes(self) -> np.ndarray:
        """|k_n| = sqrt(A_n^2 + B_n^2), n = 1..N (N/m)."""
        return np.hypot(self.cos_coefficients, self.sin_coefficients)

    def sine_form(self) -> tuple[np.ndarray, np.ndarray]:
        """[Backside-6DOF]'s form, the inverse of :func:`from_sine_series`: amplitudes k_a_n and phases
        phi_n in [-pi, pi) with k = k_m + sum_n k_a_n sin(n phi + phi_n), i.e. A_n = k_a_n
        sin(phi_n), B_n = k_a_n cos(phi_n)."""
        phases = np.arctan2(self.cos_coefficients, self.sin_coefficients)
        return self.harmonic_amplitudes, (phases + np.pi) % (2 * np.pi) - np.pi

    def evaluate(self, phase) -> np.ndarray:
        """k(phi) at mesh phases ``phase`` (rad), by direct summation."""
        phase = np.asarray(phase, dtype=float)
        value = np.full(phase.shape, self.mean)
        for n, (a, b) in enumerate(zip(self.cos_coefficients, self.sin_coefficients), start=1):
            value = value + a * np.cos(n * phase) + b * np.sin(n * phase)
        return value

    def one_cycle(self, samples: int = 512) -> tuple[np.ndarray, np.ndarray]:
        """(tau, k) over one mesh cycle, tau = phi / (2 pi) in [0, 1)."""
        tau = np.arange(samples) / samples
        return tau, self.evaluate(2 * np.pi * tau)

    def peak_to_peak(self, samples: int = 2048) -> float:
        k = self.one_cycle(samples)[1]
        return float(k.max() - k.min())

    def coefficient_row(self, harmonics: int) -> np.ndarray:
        """[mean, A_1..A_N, B_1..B_N] padded with zeros to ``harmonics`` terms (kernel layout)."""
        if harmonics < self.harmonics:
            raise ValueError(f"need at least {self.harmonics} harmonics")
        row = np.zeros(1 + 2 * harmonics)
        row[0] = self.mean
        row[1 : 1 + self.harmonics] = self.cos_coefficients
        row[1 + harmonics : 1 + harmonics + self.harmonics] = self.sin_coefficients
        return row

    def scaled(self, factor: float) -> "MeshStiffness":
        return MeshStiffness(
            self.mean * factor,
            tuple(np.multiply(self.cos_coefficients, factor)),
            tuple(np.multiply(self.sin_coefficients, factor)),
            self.source,
        )

    def constant(self) -> "MeshStiffness":
        """The same mean stiffness without fluctuation."""
        return MeshStiffness(self.mean, source=self.source + " (mean only)")


def from_sine_series(mean: float, amplitudes, phases, source: str = "fourier") -> MeshStiffness:
    """[Backside-6DOF] form ``k_m + sum_n k_a_n sin(n phi + phi_n)`` -> :class:`MeshStiffness`."""
    amplitudes, phases = np.asarray(amplitudes, float), np.asarray(phases, float)
    if amplitudes.shape != phases.shape:
        raise NlromInputError(
            f"{len(amplitudes)} stiffness harmonic amplitudes but {len(phases)} phases; "
            "allowed: as many phases as amplitudes"
        )
    return MeshStiffness(float(mean), tuple(amplitudes * np.sin(phases)), tuple(amplitudes * np.cos(phases)), source)


def from_samples(stiffness_over_cycle, harmonics: int = DEFAULT_HARMONICS, source: str = "") -> MeshStiffness:
    """Fourier coefficients of k sampled at tau = i / N, i = 0..N-1, over one mesh cycle."""
    k = np.asarray(stiffness_over_cycle, float)
    spectrum = np.fft.rfft(k) / len(k)
    harmonics = min(harmonics, len(spectrum) - 1)
    c = spectrum[1 : harmonics + 1]
    return MeshStiffness(float(spectrum[0].real), tuple(2 * c.real), tuple(-2 * c.imag), source)


def reversed_and_shifted(drive: MeshStiffness, delta: float, source: str) -> MeshStiffness:
    """k2(phi) = k1(delta - phi): A'_n = A_n cos(n delta) + B_n sin(n delta),
    B'_n = A_n sin(n delta) - B_n cos(n delta)."""
    n = np.arange(1, drive.harmonics + 1)
    a, b = np.asarray(drive.cos_coefficients), np.asarray(drive.sin_coefficients)
    c, s = np.cos(n * delta), np.sin(n * delta)
    return MeshStiffness(drive.mean, tuple(a * c + b * s), tuple(a * s - b * c), source)
