"""The paper's kinds of figure from a Recording: errors against the bound, joints against limits,
torques against limits, zeta against omega. Used by sit-experiment, sit-compare and sit-plot."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sit_controller.experiment.recording import Recording  # noqa: E402


def _joint_grid(title: str):
    fig, axes = plt.subplots(7, 1, figsize=(8, 11), sharex=True)
    fig.suptitle(title)
    return fig, axes


def _mark_horizon(ax, rec: Recording) -> None:
    ax.axvline(rec.horizon_s, color='grey', linestyle=':', linewidth=1)


def plot_errors(rec: Recording, path: Path, title: str) -> Path:
    """|e(t)| on a log scale with the Theorem-1 bound and the prescribed time T."""
    fig, ax = plt.subplots(figsize=(8, 4))
    error_norm = np.linalg.norm(rec['e'], axis=1)
    ax.semilogy(rec.t_s, np.maximum(error_norm, 1e-9), label='|e|')
    ax.axhline(rec.eps_bound, color='r', linestyle='--', label=f'Theorem 1 bound {rec.eps_bound:.3g}')
    _mark_horizon(ax, rec)
    ax.set_xlabel('t since arming [s]')
    ax.set_ylabel(f'error norm [{rec.error_unit}]')
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_joints(rec: Recording, path: Path, title: str) -> Path:
    """Joint positions and velocities with their limits (the paper's Fig. 3 a, b)."""
    fig, axes = plt.subplots(7, 2, figsize=(11, 12), sharex=True)
    fig.suptitle(title)
    for i in range(7):
        ax_q, ax_dq = axes[i]
        ax_q.plot(rec.t_s, rec['q'][:, i], label='q')
        ax_q.plot(rec.t_s, rec['x_ref'][:, i], '--', label='reference') if rec.error_unit == 'rad' else None
        for bound in (rec.q_min_rad[i], rec.q_max_rad[i]):
            ax_q.axhline(bound, color='r', linewidth=0.8)
        ax_q.set_ylabel(f'q{i + 1} [rad]')
        ax_dq.plot(rec.t_s, rec['dq'][:, i])
        for bound in (-rec.dq_max_rad_s[i], rec.dq_max_rad_s[i]):
            ax_dq.axhline(bound, color='r', linewidth=0.8)
        ax_dq.set_ylabel(f'dq{i + 1} [rad/s]')
        for ax in (ax_q, ax_dq):
            _mark_horizon(ax, rec)
    axes[0, 0].legend(fontsize=7)
    axes[-1, 0].set_xlabel('t [s]')
    axes[-1, 1].set_xlabel('t [s]')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_torques(rec: Recording, path: Path, title: str) -> Path:
    """Commanded torques u with their limits (the paper's Fig. 3 c)."""
    fig, axes = _joint_grid(title)
    for i, ax in enumerate(axes):
        ax.plot(rec.t_s, rec['u'][:, i])
        for bound in (-rec.tau_max_nm[i], rec.tau_max_nm[i]):
            ax.axhline(bound, color='r', linewidth=0.8)
        ax.set_ylabel(f'u{i + 1} [Nm]')
        _mark_horizon(ax, rec)
    axes[-1].set_xlabel('t [s]')
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_barrier(rec: Recording, path: Path, title: str) -> Path:
    """|zeta| against the barrier radius omega, and the adaptive gain a(t)."""
    fig, (ax_z, ax_a) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    ax_z.plot(rec.t_s, rec['zeta_norm'], label='|zeta|')
    ax_z.axhline(rec.omega, color='r', linestyle='--', label='omega')
    ax_z.set_ylabel('|zeta|')
    ax_z.set_title(title)
    ax_z.legend()
    ax_a.plot(rec.t_s, rec['a_gain'])
    ax_a.set_ylabel('a(t)')
    ax_a.set_xlabel('t [s]')
    for ax in (ax_z, ax_a):
        _mark_horizon(ax, rec)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_recording(rec: Recording, out_dir: Path, title: str) -> list[Path]:
    """All figures for one run into out_dir; returns their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [plot_errors(rec, out_dir / 'errors.png', title),
             plot_joints(rec, out_dir / 'joints.png', title),
             plot_torques(rec, out_dir / 'torques.png', title)]
    if np.isfinite(rec['zeta_norm']).any():
        paths.append(plot_barrier(rec, out_dir / 'barrier.png', title))
    return paths
