"""PNG plots of one run (and of a threshold sweep), written by `drake-brake simulate`."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _mark_events(ax, result) -> None:
    if result.trigger_time is not None:
        ax.axvline(result.trigger_time, color="tab:red", ls="--", lw=1, label="trigger fired")
    if result.stop_time is not None:
        ax.axvline(result.stop_time, color="tab:green", ls=":", lw=1, label="at rest")


def plot_distance(result, path: Path) -> Path:
    """Predicted minimum distance d̂ (the trigger's input, like fig 6.7's scope) and the true
    robot–obstacle distance over time, with ε."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    if len(result.predicted_t):
        ax.plot(
            result.predicted_t,
            result.predicted_distance,
            label=r"predicted minimum distance $\hat{d}$ (above $\varepsilon$: a lower bound)",
        )
    ax.plot(result.t, result.distance, color="k", lw=1, label="true distance")
    ax.axhline(result.scenario.threshold, color="tab:orange", lw=1, label="threshold ε")
    ax.axhline(0.0, color="grey", lw=0.5)
    _mark_events(ax, result)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("distance robot–obstacle [m]")
    ax.set_title(f"{result.scenario.name}: distance to the obstacle")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_ee_path(result, path: Path) -> Path:
    """The end-effector path against the obstacles (figs 6.8/6.10), top and side views."""
    names = "xyz"
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.8))
    ee = result.ee
    k_trigger = None
    if result.trigger_time is not None:
        k_trigger = int(np.argmin(np.abs(result.t - result.trigger_time)))
    for ax, axes in zip(axs, ((0, 1), (0, 2)), strict=True):
        i, j = axes
        center = ee.mean(axis=0)
        reach = max(0.3, float(np.max(np.ptp(ee, axis=0))))
        for obstacle in result.scenario.scene.obstacles:
            obstacle.draw(ax, axes, center=center, reach=reach)
        ax.plot(ee[:, i], ee[:, j], color="tab:blue", lw=1.5, label="end-effector path")
        ax.plot(ee[0, i], ee[0, j], "o", color="tab:blue", ms=5, label="start")
        if k_trigger is not None:
            ax.plot(
                ee[k_trigger, i],
                ee[k_trigger, j],
                "x",
                color="tab:red",
                ms=8,
                label="trigger fired",
            )
        ax.plot(ee[-1, i], ee[-1, j], "s", color="k", ms=5, label="end")
        ax.set_xlabel(f"{names[i]} [m]")
        ax.set_ylabel(f"{names[j]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axs[0].set_title("top view")
    axs[1].set_title("side view")
    axs[1].legend(loc="best", fontsize=8)
    final = result.summary.get("final_distance_m") if result.summary else None
    title = f"{result.scenario.name}: end-effector path"
    if final is not None:
        title += f" (final distance {final:.4f} m, ε = {result.scenario.threshold:.3f} m)"
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_joints(result, path: Path) -> Path:
    """Joint velocities (as fractions of their limits) and torques over time."""
    fig, axs = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    n = result.v.shape[1]
    for j in range(n):
        axs[0].plot(result.t, result.v[:, j] / result.velocity_limit[j], lw=1, label=f"q̇{j + 1}")
        axs[1].plot(result.t, result.tau[:, j], lw=1, label=f"τ{j + 1}")
    for ax in axs:
        _mark_events(ax, result)
        ax.grid(alpha=0.3)
    axs[0].axhline(1.0, color="grey", ls="--", lw=0.5)
    axs[0].axhline(-1.0, color="grey", ls="--", lw=0.5)
    axs[0].set_ylabel("q̇ / q̇_max")
    axs[1].set_ylabel("torque [N·m]")
    axs[1].set_xlabel("time [s]")
    axs[0].legend(loc="upper left", fontsize=7, ncol=4)
    axs[0].set_title(f"{result.scenario.name}: joint velocities and torques")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_run(result, folder: Path) -> list[Path]:
    """All the plots of one run, into folder; returns their paths."""
    folder = Path(folder)
    return [
        plot_distance(result, folder / "distance.png"),
        plot_ee_path(result, folder / "ee_path.png"),
        plot_joints(result, folder / "joints.png"),
    ]


def plot_sweep(summaries: list[dict], folder: Path) -> Path:
    """Final distance against threshold ε (Table 6.3)."""
    eps = [s["threshold_m"] for s in summaries]
    final = [s["final_distance_m"] for s in summaries]
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot(eps, final, "o-", label="final distance")
    lim = [0.0, max(eps + final) * 1.1]
    ax.plot(lim, lim, color="grey", ls="--", lw=0.8, label="final = ε")
    ax.set_xlabel("threshold ε [m]")
    ax.set_ylabel("final distance to the obstacle [m]")
    ax.set_title(f"{summaries[0]['scenario']}: threshold sweep")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(folder) / "sweep.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
