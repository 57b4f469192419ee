#!/usr/bin/env python3
"""Report Figure 5 from the bindings alone: the iLQR controller at 0.877 m/s.

The report's Figure 5 shows the variables of the iLQR controller's walk at velocity
0.877 m/s (Table 2, "Vel 0.877"). This script solves that row's optimal-control problem
(§3.3, box-FDDP) with ``biped.ocp`` and plots the planned step — joint angles, joint
velocities, the hip torques against their ±30 N·m box, and the swing-foot height against its
reference z*ₜ — with the walker drawn at five instants of the step (the points of eqs 1–12
from ``biped.Model.points``, the model of Figure 1).

    python python/examples/planned_step.py [--row vel-0.877] [--out out/planned_step.png]

Needs matplotlib (``pip install matplotlib``); nothing else but the bindings and NumPy.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import biped  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--row", default="vel-0.877", choices=biped.OCP_ROWS)
    ap.add_argument("--out", type=Path, default=Path("out/planned_step.png"))
    a = ap.parse_args()

    plan = biped.ocp(a.row)
    model = biped.Model()
    dt = plan.params["dt"]
    xs, us = plan.xs, plan.us
    t = dt * np.arange(len(xs))
    velocity = plan.foot_landing[0] / t[-1]

    fig, ax = plt.subplots(2, 3, figsize=(14, 7.5), constrained_layout=True)
    labels = ["$q_1$ stance", "$q_2$ swing", "$q_3$ torso"]
    for i in range(3):
        ax[0, 0].plot(t, xs[:, i], label=labels[i])
        ax[0, 1].plot(t, xs[:, 3 + i], label=labels[i].replace("q", r"\dot q", 1))
    ax[0, 0].axhline(plan.params["alpha"], color="grey", ls=":", label=r"$\alpha$")
    ax[0, 0].set(xlabel="t (s)", ylabel="angle (rad)", title="joint angles")
    ax[0, 1].set(xlabel="t (s)", ylabel="velocity (rad/s)", title="joint velocities")
    ax[0, 2].step(t[:-1], us[:, 0], where="post", label="$u_1$ (torso–stance)")
    ax[0, 2].step(t[:-1], us[:, 1], where="post", label="$u_2$ (torso–swing)")
    for lim in (-30, 30):
        ax[0, 2].axhline(lim, color="grey", ls=":")
    ax[0, 2].set(xlabel="t (s)", ylabel="torque (N·m)", title="hip torques (box ±30 N·m)")
    ax[1, 0].plot(t, plan.foot[:, 1], label="$z_{swf}$ planned")
    ax[1, 0].plot(t[:-1], plan.foot_reference, "--", label="$z^*_t$ reference")
    ax[1, 0].axhline(plan.params["ground"], color="brown", lw=0.8, label="ground")
    ax[1, 0].set(xlabel="t (s)", ylabel="height (m)", title="swing-foot height")
    ax[1, 1].plot(plan.foot[:, 0], plan.foot[:, 1])
    ax[1, 1].plot(*plan.foot_landing, "ko")
    ax[1, 1].set(xlabel="$x_{swf}$ (m)", ylabel="$z_{swf}$ (m)",
                 title=f"swing-foot path, lands at x = {plan.foot_landing[0]:.3f} m")
    for a_ in ax.flat[:5]:
        a_.grid(alpha=0.3)
    for a_ in (ax[0, 0], ax[0, 1], ax[0, 2], ax[1, 0]):
        a_.legend(fontsize=8)

    # The walker (Figure 1's model) at five instants of the planned step.
    s = ax[1, 2]
    names = biped.Model.point_names
    hip, torso, foot = (names.index(k) for k in ("hip", "torso", "swing_foot"))
    for k, c in zip(np.linspace(0, len(xs) - 1, 5).astype(int), plt.cm.viridis(np.linspace(0, 0.9, 5))):
        p = model.points(xs[k, :3])
        s.plot([0, p[hip, 0], p[foot, 0]], [0, p[hip, 1], p[foot, 1]], "-o", color=c, ms=3,
               label=f"t = {t[k]:.3f} s")
        s.plot([p[hip, 0], p[torso, 0]], [p[hip, 1], p[torso, 1]], "-", color=c, lw=3)
    s.axhline(plan.params["ground"], color="brown", lw=0.8)
    s.set_aspect("equal")
    s.set(xlabel="x (m)", ylabel="z (m)", title="the walker along the step")
    s.legend(fontsize=8)

    fig.suptitle(f"iLQR plan of Table 2 row {a.row} (report Fig. 5): {plan.iterations} iterations, "
                 f"cost {plan.cost:.4f}, step {plan.foot_landing[0]:.3f} m in {t[-1]:.3f} s "
                 f"= {velocity:.3f} m/s")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
