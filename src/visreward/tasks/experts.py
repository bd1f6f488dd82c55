"""Scripted experts (no learning) for the four tasks, reading privileged simulator state.

Each expert follows the :class:`visreward.tasks.base.Expert` protocol: ``reset(env, rng)``
after ``env.reset`` and ``act(env, obs)`` every step, where ``env`` is the *unwrapped* env.
Experts only act through actions; they never write the simulator state. ``noise`` adds
Gaussian action noise (a fraction of the action range, drawn from the rng given to ``reset``)
for making imperfect demonstrations; with ``noise=0`` an expert is deterministic.

- :class:`PendulumExpert`: energy-pumping swing-up, then a discrete LQR on the upright.
- :class:`ReacherExpert`: analytic 2-link inverse kinematics, computed-torque PD.
- :class:`PusherExpert`: resolved-rate control of the U-shaped wrist ("tips_arm") that cages
  the cylinder and pushes it along the object-to-goal line.
- :class:`FetchReachExpert`: clipped proportional control of the gripper on the goal.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np


class _ExpertBase:
    """Shared action post-processing: optional Gaussian noise, then clipping to the box."""

    def __init__(self, noise: float = 0.0) -> None:
        self.noise = float(noise)
        self._rng = np.random.default_rng(0)

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        """Start an episode; ``env`` is the unwrapped env, just reset."""
        self._rng = rng

    def _finish(self, env: gym.Env, action: np.ndarray) -> np.ndarray:
        space: Any = env.action_space
        low, high = np.asarray(space.low, np.float64), np.asarray(space.high, np.float64)
        action = np.asarray(action, np.float64)
        if self.noise > 0.0:
            action = action + self._rng.normal(0.0, self.noise, action.shape) * (high - low) / 2
        return np.clip(action, low, high).astype(np.float32)


def _wrap(angle: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return float((angle + np.pi) % (2.0 * np.pi) - np.pi)


def _segment_distance(point: np.ndarray, start: np.ndarray, end: np.ndarray) -> float:
    """Distance from ``point`` to the segment ``start``-``end``."""
    seg = end - start
    t = float(np.clip((point - start) @ seg / max(float(seg @ seg), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(point - start - t * seg))


def _full_mass(model: Any, data: Any) -> np.ndarray:
    """The dense joint-space inertia matrix of the current state."""
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    return mass


def _dlqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: float, iters: int = 2000) -> np.ndarray:
    """Discrete-time LQR gain ``K`` (``u = -K x``) by Riccati iteration."""
    p = q.copy()
    for _ in range(iters):
        gain = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
        p = q + a.T @ p @ (a - b @ gain)
    return gain


class PendulumExpert(_ExpertBase):
    """Pendulum-v1: bang-bang energy pumping, then LQR once close to upright.

    With ``E = thdot^2 / 2 - 15 (1 - cos th)`` (zero at rest upright) the dynamics
    ``thddot = 15 sin th + 3 u`` give ``dE/dt = 3 u thdot``, so ``u = 2 sign(-E thdot)``
    drives the energy to that of the upright as fast as the torque limit allows.
    """

    DT = 0.05
    MAX_TORQUE = 2.0

    def __init__(self, noise: float = 0.0) -> None:
        super().__init__(noise)
        dt = self.DT
        a = np.array([[1.0 + 15.0 * dt * dt, dt], [15.0 * dt, 1.0]])
        b = np.array([[3.0 * dt * dt], [3.0 * dt]])
        self._gain = _dlqr(a, b, np.diag([10.0, 1.0]), 0.1)[0]

    def act(self, env: gym.Env, obs: Any) -> np.ndarray:
        """Torque for the current (angle, velocity) state."""
        state: Any = env.unwrapped.state  # type: ignore[attr-defined]
        theta, thdot = _wrap(float(state[0])), float(state[1])
        u_lqr = -float(self._gain @ np.array([theta, thdot]))
        if abs(theta) < 0.8 and abs(u_lqr) < 3.0 * self.MAX_TORQUE:
            u = u_lqr
        else:
            energy = 0.5 * thdot * thdot - 15.0 * (1.0 - np.cos(theta))
            direction = -energy * thdot
            if abs(thdot) < 1e-3 and abs(energy) > 1e-3:
                direction = 1.0  # at rest hanging down: start the swing
            u = self.MAX_TORQUE * float(np.sign(direction))
        return self._finish(env, np.array([u]))


class ReacherExpert(_ExpertBase):
    """Reacher-v5: elbow-side-preserving analytic IK and a computed-torque PD law."""

    WN = 22.0  # closed-loop natural frequency [rad/s]; the env steps every 0.02 s
    GEAR = 200.0

    def act(self, env: gym.Env, obs: Any) -> np.ndarray:
        """Joint torques (divided by the gear) that drive the fingertip onto the target."""
        u: Any = env.unwrapped
        model, data = u.model, u.data
        base = data.body("body0").xpos[:2]
        link1 = float(model.body("body1").pos[0])
        link2 = float(model.body("fingertip").pos[0])
        dx, dy = data.body("target").xpos[:2] - base
        r2 = float(dx * dx + dy * dy)
        cos_q1 = np.clip((r2 - link1**2 - link2**2) / (2 * link1 * link2), -1.0, 1.0)
        q = data.qpos[:2].copy()
        best, best_cost = q, np.inf
        for sign in (1.0, -1.0):
            q1 = float(np.clip(sign * np.arccos(cos_q1), -3.0, 3.0))
            q0 = np.arctan2(dy, dx) - np.arctan2(link2 * np.sin(q1), link1 + link2 * np.cos(q1))
            cand = np.array([q[0] + _wrap(q0 - q[0]), q1])
            cost = float(np.sum((cand - q) ** 2))
            if cost < best_cost:
                best, best_cost = cand, cost
        qd = data.qvel[:2]
        acc = self.WN**2 * (best - q) - 2.0 * self.WN * qd
        mass = _full_mass(model, data)[:2, :2]
        tau = mass @ acc + data.qfrc_bias[:2] - data.qfrc_passive[:2]
        return self._finish(env, tau / self.GEAR)


class FetchReachExpert(_ExpertBase):
    """FetchReach-v4: PI control of the grip site, clipped to the action box.

    The action moves the mocap relative to the gripper body by ``0.05 m * action``; a
    proportional gain below one (in units of that step) settles without overshooting the
    mocap lag. The (clamped) integral only matters when the fingers rest on the table: goals
    less than ~1 cm above the table lie below the lowest reachable grip height (~0.417 m),
    and pressing down as hard as allowed gets as close as possible.
    """

    GAIN = 1.0
    INTEGRAL = 0.15
    STEP = 0.05

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        """Clear the integral."""
        super().reset(env, rng)
        self._integral = np.zeros(3)

    def act(self, env: gym.Env, obs: Any) -> np.ndarray:
        """``[dx, dy, dz, gripper]`` toward ``desired_goal``."""
        u: Any = env.unwrapped
        grip = np.asarray(u._utils.get_site_xpos(u.model, u.data, "robot0:grip"))
        error = (np.asarray(u.goal) - grip) / self.STEP
        if np.linalg.norm(error) < 0.5:  # integrate only within 2.5 cm: no windup on the way
            self._integral = np.clip(self._integral + self.INTEGRAL * error, -1.0, 1.0)
        action = np.zeros(4)
        action[:3] = self.GAIN * error + self._integral
        return self._finish(env, action)


class PusherExpert(_ExpertBase):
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


EXPERTS: dict[str, type] = {
    "pendulum": PendulumExpert,
    "reacher": ReacherExpert,
    "pusher": PusherExpert,
    "fetch-reach": FetchReachExpert,
}
