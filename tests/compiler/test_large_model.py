"""A 2000-state model builds and runs (the instance and its NX*NX matrices live on the heap),
and matches its closed form (issue 12, item 2)."""

from pathlib import Path

import numpy as np
import scipy.linalg

import servolab
from servolab import Plant

MODELS = Path(__file__).resolve().parents[1] / "models"
N, R, C, U, T = 2000, 1.0, 1e-3, 1.0, 0.5
PROBES = [1, 2, 10, 50, 100]


def chain_closed_form(times):
    """v(t) = A^-1 (e^{At} - I) b U of the RC chain at each time: A (tridiagonal) is symmetric,
    so through its eigendecomposition A = Q diag(lam) Q^T."""
    a = (np.diag(-2.0 * np.ones(N)) + np.diag(np.ones(N - 1), 1) + np.diag(np.ones(N - 1), -1)) / (R * C)
    a[-1, -1] = -1.0 / (R * C)
    b = np.zeros(N)
    b[0] = U / (R * C)
    lam, q = scipy.linalg.eigh(a)
    rows = q[np.array(PROBES) - 1]
    return np.array([rows @ (np.expm1(lam * t) / lam * (q.T @ b)) for t in times])


def test_2000_state_chain_runs_and_matches_its_closed_form(tmp_path, tube):
    fmu = servolab.build_fmu(MODELS / "RCChain.mo", "RCChain", tmp_path)
    names = [f"v[{k}]" for k in PROBES]
    with Plant.open(fmu) as chain:
        assert len(chain.state_names) == N
        times = np.linspace(0.05, T, 10)
        values = chain.sample(times, names)
    expected = chain_closed_form(times)
    for j, name in enumerate(names):
        tube("RCChain", name, times, expected[:, j], times, values[:, j], kind="CS/closed form")
