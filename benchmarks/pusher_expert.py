"""Pusher: why the scripted expert fails, and how fast physics lets the object move.

    .venv/bin/python benchmarks/pusher_expert.py --episodes 100            # both seed sets
    .venv/bin/python benchmarks/pusher_expert.py --episodes 0 --physics    # physics only
    .venv/bin/python benchmarks/pusher_expert.py --episodes 100 --bar      # the earlier expert
    .venv/bin/python benchmarks/pusher_expert.py --episodes 40 --seed-base 0  # one seed set
    .venv/bin/python benchmarks/pusher_expert.py --episodes 100 --seed-base 3000000 --run R

Episodes are driven as :func:`visreward.demos.collect.record_episode` drives them (seeded
reset, ``expert.reset(env.unwrapped, default_rng(seed))``), in ``make_env(render=False)``
envs, over the training seeds (0, 1, ...) and the test seeds (1_000_000, ...). Per episode:
success (mean D_P of the last 10 steps < threshold), initial and final D_P, the first step
with an arm-object contact, and a failure mode:

- ``no-contact``: the arm never touches the object (the push point is out of reach);
- ``stalled``: the object moved less than half of its initial distance (contact was lost,
  the expert went round again and again);
- ``slow``: it moved more than half, but the episode ended before it arrived;
- ``passed``: D_P fell below the threshold at some step, but not over the last 10 steps.

``--run R`` puts a trained run's final policy (deterministic) in the expert's place, in
``--task``'s physics (``pusher-close`` differs from ``pusher`` only in its camera). Each
report also gives the push speed (how fast D_P falls over the 30 steps from the first
contact), the arm-object contact points over those steps (the expert's corner holds about
6, one capsule 3) and the aim (the cosine of the object's first motion to the goal).

``--physics`` poses the arm kinematically (IK, no stepping) with the wrist's cross bar
pressed into the object at a range of penetrations, and reads the net contact force on the
object's slide joints (``qfrc_constraint``); the object's steady speed under that force is
force / damping. It then compares the time that a push at that speed needs with the drawn
initial distances.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from visreward.demos.collect import TEST_SEED, TRAIN_SEED
from visreward.errors import ConfigError
from visreward.tasks import SUCCESS_WINDOW, episode_success, get_task
from visreward.tasks.experts import _ExpertBase, _full_mass

PUSH_STEPS = 30  # the push's window from the first contact: its speed and contact points


def _segment_distance(point: np.ndarray, start: np.ndarray, end: np.ndarray) -> float:
    """Distance from ``point`` to the segment ``start``-``end``."""
    seg = end - start
    t = float(np.clip((point - start) @ seg / max(float(seg @ seg), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(point - start - t * seg))


# The bar-pushing expert that PusherExpert was until 2026-12-22, kept for --physics (its IK
# poses the bar) and for comparison (--bar).
class _BarPusher(_ExpertBase):
    """Pusher-v5: push the cylinder with the wrist's cross bar, steering it onto the goal.

    Contacts are frictionless, so a bar pushes the cylinder along the bar's normal wherever
    along the bar they touch. Each step an inverse-kinematics solve (damped least squares on
    a private ``MjData``, warm-started) places a point ``s`` along the bar (``s`` is a free
    variable, which extends the reach) at the Cartesian reference, keeps the bar horizontal
    and perpendicular to the object-to-goal direction ``u``, and keeps the prongs off the
    table; a computed-torque joint PD with velocity feed-forward tracks that solution.

    Phases: go behind the object (above it when the straight path would hit it; the choice is
    latched until the bar is behind the object, so it cannot chatter), then push
    with the bar held at a fixed penetration ``PEN`` into the object, reduced near the goal
    in proportion to the signed distance left so the object stops on it. The object body is
    nearly massless, so MuJoCo makes its contacts extremely soft: the push force grows with
    penetration (about 0.034 N at 25 mm, where the capsule-cylinder contact has three
    points) and the object moves at only ~0.065 m/s. ``PEN`` sits at that force optimum;
    pushes longer than ~0.2 m do not finish within 100 steps.
    """

    CONTACT = 0.07  # object radius + bar radius
    Z_HIGH = -0.17  # bar height when travelling above the object
    Z_PUSH = -0.275  # bar height when pushing (object spans -0.325..-0.225)
    GAP = 0.03  # clearance behind the object before the push starts
    CLEAR = 0.095  # bar paths closer than this to the object travel above it
    PEN = 0.029  # target bar penetration into the (very soft) object contact
    PEN_OFFSET = 0.006  # the contact margin pushes even at zero penetration
    PEN_GAIN = 3.0  # penetration per metre left to the goal, near the goal
    FREEZE = 0.015  # stop re-aiming the push this close to the goal
    SPEED = 2.0  # Cartesian reference speed limit [m/s]
    S_MAX = 0.09  # contact offset along the bar (prongs sit at +-0.1)
    WN = 16.0  # joint PD natural frequency [rad/s]
    DT = 0.05

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        """Plan from the object and goal positions after ``env.reset``."""
        super().reset(env, rng)
        u: Any = env.unwrapped
        self._model = u.model
        self._ik_data = mujoco.MjData(u.model)
        self._tip = u.model.body("tips_arm").id
        self._low = u.model.jnt_range[:7, 0].copy()
        self._high = u.model.jnt_range[:7, 1].copy()
        self._q_ref = u.data.qpos[:7].copy()
        self._s = 0.0
        self._ref = u.data.xpos[self._tip].copy()
        self._phase = "approach"
        self._dir = self._direction(u)
        self._over = True  # travel above the object until behind it

    def _y_axis(self, data: Any) -> np.ndarray:
        return data.xmat[self._tip].reshape(3, 3)[:, 1]

    @staticmethod
    def _direction(u: Any) -> np.ndarray:
        delta = u.data.body("goal").xpos[:2] - u.data.body("object").xpos[:2]
        return np.array([*(delta / max(float(np.linalg.norm(delta)), 1e-9)), 0.0])

    def _ik(self, target: np.ndarray, direction: np.ndarray, iters: int = 12) -> None:
        """Refine ``self._q_ref`` / ``self._s`` so bar point ``s`` sits at ``target``."""
        model, data = self._model, self._ik_data
        z = np.array([0.0, 0.0, 1.0])
        jac_p, jac_r = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        q, s = self._q_ref.copy(), self._s
        for _ in range(iters):
            data.qpos[:7] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            mujoco.mj_jacBody(model, data, jac_p, jac_r, self._tip)
            rot = data.xmat[self._tip].reshape(3, 3)
            x_ax, y_ax = rot[:, 0], rot[:, 1]
            jr = jac_r[:, :7]
            skew = np.array(
                [[0, -y_ax[2], y_ax[1]], [y_ax[2], 0, -y_ax[0]], [-y_ax[1], y_ax[0], 0]]
            )
            rows = [np.hstack([jac_p[:, :7] - s * skew @ jr, y_ax[:, None]])]
            res = [target - (data.xpos[self._tip] + s * y_ax)]
            rows.append(np.hstack([np.cross(y_ax, direction) @ jr, 0.0])[None])
            res.append(np.array([-(y_ax @ direction)]))
            rows.append(0.5 * np.hstack([np.cross(y_ax, z) @ jr, 0.0])[None])
            res.append(np.array([-0.5 * (y_ax @ z)]))
            if x_ax[2] < -0.25:  # prongs pointing down at the table
                rows.append(np.hstack([np.cross(x_ax, z) @ jr, 0.0])[None])
                res.append(np.array([-0.25 - x_ax[2]]))
            jac, err = np.vstack(rows), np.concatenate(res)
            step = jac.T @ np.linalg.solve(jac @ jac.T + 1e-3 * np.eye(len(err)), err)
            q = np.clip(q + step[:7], self._low, self._high)
            s = float(np.clip(s + step[7] - 0.05 * s, -self.S_MAX, self.S_MAX))
        self._q_ref, self._s = q, s

    def act(self, env: gym.Env, obs: Any) -> np.ndarray:
        """Joint torques for the current phase."""
        u: Any = env.unwrapped
        data = u.data
        obj, goal = data.body("object").xpos.copy(), data.body("goal").xpos.copy()
        delta = goal[:2] - obj[:2]
        dist = float(np.linalg.norm(delta))
        tip = data.xpos[self._tip]
        point = tip + self._s * self._y_axis(data)  # the bar point steered by the IK
        if self._phase == "push" and dist > self.FREEZE:
            self._dir = self._direction(u)
        d3 = self._dir
        rel = point[:2] - obj[:2]
        along = float(rel @ d3[:2])
        across = float(rel @ np.array([-d3[1], d3[0]]))
        lost = along > -0.025 or abs(across) > 0.045
        if self._phase == "push" and dist > 2 * self.FREEZE and lost:
            self._phase = "approach"  # passed through or slipped off: go round again
            self._dir = self._direction(u)
            d3 = self._dir
            self._over = True
        if self._phase == "approach":
            behind = obj - (self.CONTACT + self.GAP) * d3
            if self._over and (
                np.linalg.norm(point[:2] - behind[:2]) < 0.02
                or _segment_distance(obj[:2], point[:2], behind[:2]) > self.CLEAR
            ):
                self._over = False  # latched: descend once behind (or on a clear path)
            desired = np.array([behind[0], behind[1], self.Z_HIGH if self._over else self.Z_PUSH])
            if np.linalg.norm(point[:2] - behind[:2]) < 0.02 and abs(tip[2] - self.Z_PUSH) < 0.015:
                self._phase = "push"
        if self._phase == "push":
            # signed distance: after an overshoot the bar backs off instead of pushing on
            pen = min(self.PEN, self.PEN_GAIN * float(delta @ d3[:2]) - self.PEN_OFFSET)
            desired = obj - (self.CONTACT - pen) * d3
            desired[2] = self.Z_PUSH
        move = desired - self._ref
        limit = self.SPEED * self.DT
        if np.linalg.norm(move) > limit:
            move *= limit / np.linalg.norm(move)
        self._ref = self._ref + move
        q_prev = self._q_ref
        self._ik(self._ref, d3)
        qd_ref = (self._q_ref - q_prev) / self.DT
        model = u.model
        q, qd = data.qpos[:7], data.qvel[:7]
        acc = self.WN**2 * (self._q_ref - q) + 2.0 * self.WN * (qd_ref - qd)
        tau = _full_mass(model, data)[:7, :7] @ acc + data.qfrc_bias[:7] - data.qfrc_passive[:7]
        return self._finish(env, tau)


def _arm_contacts(m: Any, d: Any, obj: int) -> int:
    """Contact points between body ``obj`` and the arm (body 0, the world, is the table)."""
    return sum(1 for c in d.contact[: d.ncon]
               if obj in (m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2])
               and 0 not in (m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]))


def _static_push(m: Any, d: Any, qpos0: np.ndarray, q: np.ndarray, obj: int,
                 direction: np.ndarray) -> tuple[float, int]:
    """The arm posed at joint angles ``q`` (the rest of the state ``qpos0``, at rest): the
    constraint force on the object's slide joints along ``direction`` (xy) and its contact
    points with the arm."""
    d.qpos[:] = qpos0
    d.qpos[:7] = q
    d.qvel[:] = 0.0
    d.ctrl[:] = 0.0
    mujoco.mj_forward(m, d)
    force_xy = d.qfrc_constraint[[m.joint("obj_slidex").dofadr[0],
                                  m.joint("obj_slidey").dofadr[0]]]
    return float(force_xy @ direction), _arm_contacts(m, d, obj)


def episode(task: Any, env: Any, seed: int, bar: bool = False,
            corner: float | None = None, policy: Any = None) -> dict[str, Any]:
    """One seeded episode of the registered expert, one ``corner`` of it, ``_BarPusher``
    or a trained ``policy`` (deterministic), and its failure mode. ``aim``: the cosine
    between the object's displacement over the 10 steps from the first contact and the
    start's object-to-goal direction (1: pushed straight at the goal)."""
    u = env.unwrapped
    obj = u.model.body("object").id
    obs, _ = env.reset(seed=seed)
    if policy is None:
        expert = _BarPusher() if bar else task.expert()
        if corner is not None:
            expert.corner = corner
        expert.reset(u, np.random.default_rng(seed))
    to_goal = u.data.body("goal").xpos[:2] - u.data.body("object").xpos[:2]
    start, contact, measures, xy, points = task.measure(env), None, [], [], []
    for step in range(task.episode_steps):
        act = expert.act(u, obs) if policy is None else policy.predict(obs, deterministic=True)[0]
        obs, *_ = env.step(act)
        measures.append(task.measure(env))
        xy.append(u.data.body("object").xpos[:2].copy())
        points.append(_arm_contacts(u.model, u.data, obj))
        if contact is None and points[-1]:
            contact = step + 1
    m = np.asarray(measures)
    ok = episode_success(m, task.threshold)
    final = float(m[-SUCCESS_WINDOW:].mean())
    if ok:
        mode = "success"
    elif contact is None:
        mode = "no-contact"
    elif m.min() < task.threshold:
        mode = "passed"
    elif start - final < 0.5 * start:
        mode = "stalled"
    else:
        mode = "slow"
    return {"seed": seed, "success": ok, "start": start, "final": final, "contact": contact,
            "min": float(m.min()), "mode": mode, "aim": _aim(xy, contact, to_goal),
            "speed": _push_speed(m, contact, u.dt),
            "points": None if contact is None else float(np.mean(
                points[contact - 1:contact - 1 + PUSH_STEPS]))}


def _push_speed(m: np.ndarray, contact: int | None, dt: float) -> float | None:
    """How fast D_P falls over the ``PUSH_STEPS`` from the first contact [m/s]; None
    without contact or where fewer steps are left."""
    if contact is None or contact + PUSH_STEPS > len(m):
        return None
    return float((m[contact - 1] - m[contact - 1 + PUSH_STEPS]) / (PUSH_STEPS * dt))


def _aim(xy: list[np.ndarray], contact: int | None, to_goal: np.ndarray) -> float | None:
    """The cosine between the object's displacement over the 10 steps from ``contact`` and
    ``to_goal``; None without contact or where it moved under 5 mm."""
    if contact is None:
        return None
    i = contact - 1
    moved = xy[min(i + 10, len(xy) - 1)] - xy[max(i - 1, 0)]
    if np.linalg.norm(moved) < 0.005:
        return None
    return float(moved @ to_goal / (np.linalg.norm(moved) * np.linalg.norm(to_goal)))


def report(name: str, rows: list[dict[str, Any]]) -> None:
    succ = np.array([r["success"] for r in rows])
    start = np.array([r["start"] for r in rows])
    print(f"\n{name}: {len(rows)} episodes, success {100 * succ.mean():.0f}%")
    modes = [r["mode"] for r in rows]
    print("  modes:", {k: modes.count(k) for k in ("success", "no-contact", "stalled", "slow",
                                                     "passed")})
    contacts = [r["contact"] for r in rows if r["contact"] is not None]
    if contacts:
        print(f"  first contact: step {min(contacts)} to {max(contacts)}, "
              f"median {int(np.median(contacts))}")
    speeds = [r["speed"] for r in rows if r["speed"] is not None]
    if speeds:
        print(f"  push speed (D_P's fall over the {PUSH_STEPS} steps from the first contact): "
              f"median {np.median(speeds):.3f} m/s, quartiles {np.percentile(speeds, 25):.3f}-"
              f"{np.percentile(speeds, 75):.3f}")
    points = [r["points"] for r in rows if r["points"] is not None]
    if points:
        print(f"  arm-object contact points over the {PUSH_STEPS} steps from the first contact: "
              f"median {np.median(points):.1f} (the corner holds 6, a capsule alone 3)")
    for label, ok in (("successes", True), ("failures", False)):
        touched = [r for r in rows if r["success"] == ok and r["contact"] is not None]
        aims = [r["aim"] for r in touched if r["aim"] is not None]
        if aims:
            unmoved = len(touched) - len(aims)
            print(f"  {label}' aim (cosine of the first push to the goal): median "
                  f"{np.median(aims):.2f}, under 0.7 in {sum(a < 0.7 for a in aims)} "
                  f"of {len(aims)}" + (f" ({unmoved} more moved the object under 5 mm "
                                       "in the 10 steps from contact: no aim)"
                                       if unmoved else ""))
    for lo, hi in ((0.17, 0.2), (0.2, 0.25), (0.25, 0.3), (0.3, 0.4)):
        sel = (start >= lo) & (start < hi)
        if sel.any():
            print(f"  D0 {lo:.2f}-{hi:.2f} m: {sel.sum():3d} episodes, success "
                  f"{100 * succ[sel].mean():3.0f}%")


def _bar_force(task: Any, seed: int, pens: np.ndarray) -> list[tuple[float, float, int]]:
    """(penetration, net force along the push line, arm-object contact points)."""
    env = task.make_env(render=False)
    u = env.unwrapped
    m, d = u.model, u.data
    env.reset(seed=seed)
    expert = _BarPusher()
    expert.reset(u, np.random.default_rng(seed))
    obj_id = m.body("object").id
    obj = d.body("object").xpos.copy()
    line = d.body("goal").xpos[:2] - obj[:2]
    direction = np.array([*(line / np.linalg.norm(line)), 0.0])
    qpos0 = d.qpos.copy()
    out = []
    for pen in pens:
        target = obj - (expert.CONTACT - pen) * direction
        target[2] = expert.Z_PUSH
        for _ in range(5):
            expert._ik(target, direction, iters=40)
        force, points = _static_push(m, d, qpos0, expert._q_ref, obj_id, direction[:2])
        out.append((float(pen), force, points))
    env.close()
    return out


def _corner_force(task: Any, seed: int, pens: np.ndarray) -> list[tuple[float, float, int]]:
    """As :func:`_bar_force`, but with the U-shaped wrist held flat (prongs horizontal) and the
    object in its inner corner, touching the bar and one prong, pushed along the diagonal."""
    env = task.make_env(render=False)
    u = env.unwrapped
    m, d = u.model, u.data
    env.reset(seed=seed)
    tip, obj_id = m.body("tips_arm").id, m.body("object").id
    low, high = m.jnt_range[:7, 0], m.jnt_range[:7, 1]
    obj = d.body("object").xpos.copy()
    line = d.body("goal").xpos[:2] - obj[:2]
    push = line / np.linalg.norm(line)
    qpos0, q = d.qpos.copy(), d.qpos[:7].copy()
    ik = mujoco.MjData(m)
    x = np.array([push[0] + push[1], push[1] - push[0], 0.0]) / np.sqrt(2)  # push turned -45 deg
    y = np.cross([0.0, 0.0, 1.0], x)
    rot = np.c_[x, y, np.cross(x, y)]
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    out = []
    for pen in pens:
        a = 0.07 - pen  # object centre in the wrist frame: a from the bar, a from the prong
        pos = obj - rot @ np.array([a, a - 0.1, 0.0])
        for _ in range(200):  # damped least squares on the full pose
            ik.qpos[:] = qpos0
            ik.qpos[:7] = q
            mujoco.mj_kinematics(m, ik)
            mujoco.mj_comPos(m, ik)
            mujoco.mj_jacBody(m, ik, jp, jr, tip)
            cur = ik.xmat[tip].reshape(3, 3)
            err = np.concatenate([pos - ik.xpos[tip],
                                  0.5 * sum(np.cross(cur[:, i], rot[:, i]) for i in range(3))])
            jac = np.vstack([jp[:, :7], jr[:, :7]])
            q = np.clip(q + jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err),
                        low, high)
        force, points = _static_push(m, d, qpos0, q, obj_id, push)
        out.append((float(pen), force if np.linalg.norm(err) < 1e-3 else float("nan"), points))
    env.close()
    return out


def physics(task: Any, n_starts: int) -> None:
    env = task.make_env(render=False)
    u = env.unwrapped
    m = u.model
    dof = m.joint("obj_slidex").dofadr[0]
    damping, armature = float(m.dof_damping[dof]), float(m.dof_armature[dof])
    body = m.body("object").id
    print(f"\nphysics: dt {u.dt} s ({u.frame_skip} x {m.opt.timestep} s), episode "
          f"{task.episode_steps * u.dt:.1f} s; action box "
          f"[{env.action_space.low[0]}, {env.action_space.high[0]}]")
    print(f"  object: mass {m.body_mass[body]:.3g} kg, slide armature {armature}, damping "
          f"{damping} N s/m (speed time constant {armature / damping:.2f} s), "
          f"invweight0 {m.body_invweight0[body][0]:.4g}")
    rows = _bar_force(task, 1, np.arange(0.0, 0.0651, 0.005))
    print("  bar pressed into the object (seed 1's start): penetration, force, points, "
          "steady speed")
    for pen, force, points in rows:
        print(f"    {1000 * pen:4.0f} mm  {force:.4f} N  {points}  {force / damping:.3f} m/s")
    v_max = max(f for _, f, _ in rows) / damping
    corner = _corner_force(task, 1, np.arange(0.005, 0.0451, 0.005))
    print("  object in the flat wrist's inner corner (bar and prong), pushed diagonally:")
    for pen, force, points in corner:
        print(f"    {1000 * pen:4.0f} mm  {force:.4f} N  {points}  {force / damping:.3f} m/s")
    v_corner = float(np.nanmax([f for _, f, _ in corner])) / damping
    starts = []
    for seed in range(TRAIN_SEED, TRAIN_SEED + n_starts):
        env.reset(seed=seed)
        starts.append(task.measure(env))
    start = np.array(starts)
    print(f"  initial D_P over seeds {TRAIN_SEED}..{TRAIN_SEED + n_starts - 1}: "
          f"{start.min():.3f} to {start.max():.3f} m, median {np.median(start):.3f}")
    horizon = (task.episode_steps - SUCCESS_WINDOW / 2) * u.dt
    for v in (v_max, v_corner):
        for approach in (0.0, 0.55):
            need = (start - task.threshold) / v + approach
            print(f"  push at {v:.3f} m/s after a {approach:.2f} s approach: "
                  f"{100 * (need > horizon).mean():.0f}% of starts need more than "
                  f"{horizon:.2f} s")
    env.close()


def corner_choices(task: Any, seeds: range) -> None:
    """The corner the free expert chooses on each seed, beside the push's direction."""
    env = task.make_env(render=False)
    rows = []
    for seed in seeds:
        env.reset(seed=seed)
        expert = task.expert()
        expert.reset(env.unwrapped, np.random.default_rng(seed))
        d = env.unwrapped.data
        push = d.body("goal").xpos[:2] - d.body("object").xpos[:2]
        rows.append((float(np.degrees(np.arctan2(push[1], push[0]))), expert._k, seed))
    env.close()
    share = np.mean([k > 0 for _, k, _ in rows])
    print(f"corner choices, seeds {seeds.start}..{seeds.stop - 1}: +1 in {share:.0%}")
    for angle, k, seed in sorted(rows):
        print(f"  push direction {angle:6.1f} deg  corner {k:+.0f}  (seed {seed})")


def _policy(run: str) -> Any:
    """A run folder's final model (its spec names the algorithm and engine)."""
    from visreward.agents.spec import load_run

    return load_run(Path(run))[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--task", default="pusher")
    parser.add_argument("--physics", action="store_true")
    parser.add_argument("--threshold", type=float, default=None,
                        help="the success threshold in m (default: the task's, 0.01)")
    parser.add_argument("--verbose", action="store_true", help="print every episode")
    parser.add_argument("--bar", action="store_true",
                        help="run the earlier bar-pushing expert instead of PusherExpert")
    parser.add_argument("--seed-base", type=int, default=None,
                        help="one seed set starting here instead of training and test seeds")
    parser.add_argument("--corner", type=float, choices=(1.0, -1.0), default=None,
                        help="PusherExpert pushing with this corner always")
    parser.add_argument("--run", default=None, metavar="RUN",
                        help="a trained run's final policy (deterministic) instead of the expert")
    parser.add_argument("--choices", type=int, default=0, metavar="N",
                        help="print the corner the expert chooses on seeds 1..N")
    args = parser.parse_args()
    task = get_task(args.task, threshold=args.threshold)
    try:  # before any work: load_run refuses a folder that holds no finished run
        policy = _policy(args.run) if args.run else None
    except ConfigError as exc:
        parser.error(f"--run: {exc}")
    if args.episodes:
        env = task.make_env(render=False)
        sets = (("training seeds", TRAIN_SEED), ("test seeds", TEST_SEED))
        if args.seed_base is not None:
            sets = (("seeds", args.seed_base),)
        for name, base in sets:
            t0 = time.perf_counter()
            rows = [episode(task, env, base + i, args.bar, args.corner, policy)
                    for i in range(args.episodes)]
            if args.verbose:
                for r in rows:
                    print(r)
            report(f"{name} {base}..{base + args.episodes - 1}", rows)
            print(f"  ({time.perf_counter() - t0:.0f} s)")
        env.close()
    if args.physics:
        physics(task, max(args.episodes, 100))
    if args.choices:
        corner_choices(task, range(1, args.choices + 1))


if __name__ == "__main__":
    main()
