"""Scripted experts (no learning) for the four tasks, reading privileged simulator state.

Each expert follows the :class:`visreward.tasks.base.Expert` protocol: ``reset(env, rng)``
after ``env.reset`` and ``act(env, obs)`` every step, where ``env`` is the *unwrapped* env.
Experts only act through actions; they never write the simulator state. ``noise`` adds
Gaussian action noise (a fraction of the action range, drawn from the rng given to ``reset``)
for making imperfect demonstrations; with ``noise=0`` an expert is deterministic.

- :class:`PendulumExpert`: energy-pumping swing-up, then a discrete LQR on the upright.
- :class:`ReacherExpert`: analytic 2-link inverse kinematics, computed-torque PD.
- :class:`PusherExpert`: pushes the cylinder with the inner corner of the flat U-shaped wrist
  ("tips_arm"), placed by a bounded least-squares IK, along the object-to-goal line.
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


def _unit(v: np.ndarray) -> np.ndarray:
    """``v`` scaled to unit length."""
    return np.asarray(v / max(float(np.linalg.norm(v)), 1e-9))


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
    """Pusher-v5: push the cylinder with the inner corner of the flat U-shaped wrist.

    The wrist ("tips_arm") is a U: a cross bar and two prongs, capsules of radius 0.02 m, held
    flat (both in the horizontal plane). The cylinder (radius 0.05) sits in the inner corner of
    the bar and one prong, and the wrist pushes it along the corner's bisector, which is kept
    on the object-to-goal direction ``p``. The object is nearly massless, so MuJoCo makes its
    contacts very soft (~0.41 N per metre of penetration per contact point); the corner gives
    six contact points (three per capsule) against the bar's three, so the object moves at
    ~0.093 m/s against ~0.068 for a push with the bar alone, and the 90-degree V holds it
    laterally: contacts are frictionless, so a flat bar lets it slide off sideways.

    Reset: a bounded least-squares IK (``scipy.optimize.least_squares``, analytic Jacobian,
    joint limits as bounds, on a private ``MjData``) places the corner's contact point just
    behind the object, from the current pose and a fixed set of random starts, for each of
    the two corners (prong on either side of the push line). Each candidate is followed along
    the straight push to the goal; the one with the smallest worst IK cost (position, bisector
    off ``p``, wrist tilt) plus a weight on its bang-bang travel time (the shoulder lift is
    the slow joint) is kept. Joint limits and objects near the base are handled there: the
    solver stays inside the bounds and the cost steers away from solutions that would pin the
    wrist at a limit later in the push. Orientation is a soft cost (bisector, flatness), so
    where the exact pose is out of reach the IK trades a few degrees of it for position.

    Travel: a joint-space reference, the sum of two cosine profiles (start to a hover pose
    0.085 m above the push pose, hover to push pose), started together when the sampled wrist
    path stays clear of the object, otherwise staggered; it is handed to the IK once the
    descent profile ends, usually before the hover term has finished, which cuts the corner
    (the push starts at step 11-17 on most seeds). Push: each step the IK (warm-started)
    places the corner point at ``obj + delta * p`` (``delta`` = ``DELTA``, 3.5 cm of
    penetration along ``p``) reached at ``V_REF``, with ``p`` re-aimed at the goal each step
    until 3 cm from it; near the goal ``delta = min(DELTA, GAIN * remaining + DF)``, so the
    corner stops where the object, pressed with zero force, sits on the goal, and the object
    settles there without coasting past. A computed-torque joint PD with velocity
    feed-forward tracks the IK solution.

    Measured 2026-12-22 (``benchmarks/pusher_expert.py --episodes 100``, docs/results/tasks.md
    "Pusher's scripted expert"): success in 95% of training seeds 0..99 and 92% of test seeds
    1_000_000..1_000_099 (the bar-pushing expert it replaces: 55% / 40%); first contact at
    step 11-23 (median 15, against 21-22); no episode without contact or stalled. The losses
    are the longest pushes (D0 ~0.35 m: seed 0 ends 3 cm short) and objects that come to rest
    just over 1 cm from the goal (10-16 mm).
    """

    A0 = 0.07  # object radius + capsule radius: contact distance from a capsule's axis
    Z_PUSH = -0.275  # wrist plane when pushing (object spans -0.325..-0.225)
    Z_HOVER = -0.19  # wrist plane above the object
    GAP = 0.015  # corner clearance behind the object before the push
    DELTA = 0.035  # corner lead along p while pushing (~25 mm into each wall)
    GAIN = 1.5  # lead per metre left to the goal, near the goal
    DF = -0.004  # lead at the goal (the contact margin pushes at zero penetration)
    FREEZE = 0.03  # stop re-aiming the push this close to the goal
    V_REF = 0.25  # Cartesian reference speed limit in the push [m/s]
    WN = 16.0  # joint PD natural frequency [rad/s]
    DT = 0.05
    TAU = 1.5  # torque assumed available for travel-time estimates [N m]
    T_MIN = 0.1  # added to each travel profile's duration [s]
    W_TIME = 0.02  # IK-candidate cost per second of travel
    CLEAR = 0.005  # clearance between the wrist and the object on the travel path
    W_YAW, W_FLAT, W_Z, W_REG = 0.3, 0.1, 0.5, 0.003  # IK residual weights
    C_YAW = 0.03  # candidate cost per unit |bisector - p|

    def __init__(self, noise: float = 0.0, corner: float | None = None) -> None:
        """``corner``: None (the default) chooses the corner per episode, by the IK cost;
        +1 or -1 pushes with that one always (the prong at wrist y = -0.1 or +0.1)."""
        super().__init__(noise)
        if corner not in (None, 1.0, -1.0):
            raise ValueError(f"corner must be None, 1 or -1, got {corner!r}")
        self.corner = corner

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        """Choose the corner and the IK branch, and plan the travel, after ``env.reset``."""
        super().reset(env, rng)
        u: Any = env.unwrapped
        m = u.model
        self._model, self._ik_data = m, mujoco.MjData(m)
        self._tip = m.body("tips_arm").id
        self._low, self._high = m.jnt_range[:7, 0].copy(), m.jnt_range[:7, 1].copy()
        self._jp, self._jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        obj = u.data.body("object").xpos[:2].copy()
        goal = u.data.body("goal").xpos[:2].copy()
        p = _unit(goal - obj)
        q_now = u.data.qpos[:7].copy()
        self._mdiag = np.diag(_full_mass(m, u.data)[:7, :7]).copy()
        starts = [q_now, *np.random.default_rng(7).uniform(self._low, self._high, (7, 7))]
        pre = self._point(obj, p, -self.GAP, self.Z_PUSH)
        best: tuple[float, float, np.ndarray] | None = None
        for k in (1.0, -1.0) if self.corner is None else (float(self.corner),):
            for q0 in starts:
                q = self._solve(q0, k, pre, p, qn=q0, nfev=60)
                travel = self.W_TIME * self._bang_bang(q_now, q)
                worst = self._cost(q, k, pre, p)
                if best is not None and worst + travel > best[0]:
                    continue
                qq = q
                for t in np.linspace(0.1, 1.0, 6):
                    target = self._point(obj + t * (goal - obj), p, self.DELTA, self.Z_PUSH)
                    qq = self._solve(qq, k, target, p, nfev=30)
                    worst = max(worst, self._cost(qq, k, target, p))
                if best is None or worst + travel < best[0]:
                    best = (worst + travel, k, q)
        assert best is not None
        _, self._k, q_pre = best
        self._p = p
        hover = self._point(obj, p, -self.GAP, self.Z_HOVER)
        self._q0, self._q_pre = q_now, q_pre
        self._q_hov = self._solve(q_pre, self._k, hover, p, nfev=60)
        self._t1 = self._duration(q_now, self._q_hov)
        self._t2 = self._duration(self._q_hov, q_pre)
        self._t, self._t_off = 0.0, self._t1
        for frac in np.linspace(0.0, 0.9, 10):
            if self._path_clear(obj, frac * self._t1):
                self._t_off = frac * self._t1
                break
        self._phase = "travel"
        self._q_ref = q_now.copy()
        self._ref = pre

    @staticmethod
    def _point(obj: np.ndarray, p: np.ndarray, along: float, z: float) -> np.ndarray:
        return np.array([obj[0] + along * p[0], obj[1] + along * p[1], z])

    def _bang_bang(self, qa: np.ndarray, qb: np.ndarray) -> float:
        """Slowest joint's bang-bang time at torque ``TAU`` (diagonal inertia)."""
        return float(np.sqrt(np.max(4.0 * np.abs(qb - qa) * self._mdiag / self.TAU)))

    def _duration(self, qa: np.ndarray, qb: np.ndarray) -> float:
        return self._bang_bang(qa, qb) + self.T_MIN

    @staticmethod
    def _profile(x: float) -> float:
        x = min(max(x, 0.0), 1.0)
        return float(0.5 - 0.5 * np.cos(np.pi * x))

    def _travel_q(self, t: float, t_off: float) -> np.ndarray:
        return (
            self._q0
            + self._profile(t / self._t1) * (self._q_hov - self._q0)
            + self._profile((t - t_off) / self._t2) * (self._q_pre - self._q_hov)
        )

    def _path_clear(self, obj: np.ndarray, t_off: float) -> bool:
        """Whether the wrist's capsules stay clear of the object while travelling."""
        ends = (((0, -0.1), (0, 0.1)), ((0, -0.1), (0.1, -0.1)), ((0, 0.1), (0.1, 0.1)))
        for s in np.linspace(0.0, 1.0, 31):
            data = self._ik_data
            data.qpos[:7] = self._travel_q(s * (t_off + self._t2), t_off)
            mujoco.mj_kinematics(self._model, data)
            pos, rot = data.xpos[self._tip], data.xmat[self._tip].reshape(3, 3)
            for a, b in ends:
                for f in np.linspace(0.0, 1.0, 6):
                    local = np.array([a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), 0.0])
                    point = pos + rot @ local
                    near = np.linalg.norm(point[:2] - obj) < self.A0 + self.CLEAR
                    if point[2] < -0.195 and near:  # object top -0.225, capsule radius 0.02
                        return False
        return True

    def _corner(self, q: np.ndarray, k: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Corner contact point (world), wrist rotation and the point's offset; fills the
        Jacobians. ``k`` = +1: the prong at wrist y = -0.1, -1: at +0.1."""
        m, data = self._model, self._ik_data
        data.qpos[:7] = q
        mujoco.mj_kinematics(m, data)
        mujoco.mj_comPos(m, data)
        mujoco.mj_jacBody(m, data, self._jp, self._jr, self._tip)
        rot = data.xmat[self._tip].reshape(3, 3).copy()
        offset = rot @ np.array([self.A0, k * (self.A0 - 0.1), 0.0])
        return data.xpos[self._tip] + offset, rot, offset

    @staticmethod
    def _bisector(rot: np.ndarray, k: float) -> np.ndarray:
        return (rot[:, 0] + k * rot[:, 1]) / np.sqrt(2.0)

    def _cost(self, q: np.ndarray, k: float, target: np.ndarray, p: np.ndarray) -> float:
        point, rot, _ = self._corner(q, k)
        err = point - target
        return float(
            np.linalg.norm(err[:2]) + 0.5 * abs(err[2])
            + self.C_YAW * np.linalg.norm(self._bisector(rot, k)[:2] - p)
            + 0.05 * max(abs(rot[2, 0]), abs(rot[2, 1]))
        )

    def _solve(
        self, q0: np.ndarray, k: float, target: np.ndarray, p: np.ndarray,
        qn: np.ndarray | None = None, nfev: int = 20,
    ) -> np.ndarray:
        """Joint angles that put the corner point at ``target`` with the bisector on ``p`` and
        the wrist flat (soft), within the joint limits."""
        q_nom = q0 if qn is None else qn
        wv = np.array([1.0, 1.0, self.W_Z])

        def fun(q: np.ndarray) -> np.ndarray:
            point, rot, _ = self._corner(q, k)
            return np.concatenate([
                wv * (point - target), self.W_YAW * (self._bisector(rot, k)[:2] - p[:2]),
                self.W_FLAT * rot[2, :2], self.W_REG * (q - q_nom),
            ])

        def jac(q: np.ndarray) -> np.ndarray:
            _, rot, offset = self._corner(q, k)
            jp, jr = self._jp[:, :7], self._jr[:, :7]
            jx, jy = np.cross(jr.T, rot[:, 0]).T, np.cross(jr.T, rot[:, 1]).T
            return np.vstack([
                wv[:, None] * (jp + np.cross(jr.T, offset).T),
                self.W_YAW * ((jx + k * jy) / np.sqrt(2.0))[:2],
                self.W_FLAT * jx[2][None], self.W_FLAT * jy[2][None],
                self.W_REG * np.eye(7),
            ])

        from scipy.optimize import least_squares  # here: scipy's import only where it is used

        start = np.clip(q0, self._low + 1e-7, self._high - 1e-7)
        sol = least_squares(fun, start, jac=jac, bounds=(self._low, self._high), method="trf",
                            max_nfev=nfev, xtol=1e-10, ftol=1e-10)
        return np.asarray(sol.x)

    def act(self, env: gym.Env, obs: Any) -> np.ndarray:
        """Joint torques for the current phase."""
        u: Any = env.unwrapped
        data = u.data
        obj = data.body("object").xpos[:2].copy()
        goal = data.body("goal").xpos[:2].copy()
        q_prev = self._q_ref.copy()
        if self._phase == "travel":
            self._t += self.DT
            self._q_ref = self._travel_q(self._t, self._t_off)
            if self._t >= self._t_off + self._t2 - 1e-9:
                self._phase = "push"
        else:
            if float(np.linalg.norm(goal - obj)) > self.FREEZE:
                self._p = _unit(goal - obj)
            p = self._p
            lead = min(self.DELTA, self.GAIN * float((goal - obj) @ p) + self.DF)
            move = self._point(obj, p, lead, self.Z_PUSH) - self._ref
            limit = self.V_REF * self.DT
            if np.linalg.norm(move) > limit:
                move *= limit / np.linalg.norm(move)
            self._ref = self._ref + move
            self._q_ref = self._solve(self._q_ref, self._k, self._ref, p, nfev=15)
        qd_ref = (self._q_ref - q_prev) / self.DT
        q, qd = data.qpos[:7], data.qvel[:7]
        acc = self.WN**2 * (self._q_ref - q) + 2.0 * self.WN * (qd_ref - qd)
        tau = _full_mass(u.model, data)[:7, :7] @ acc + data.qfrc_bias[:7] - data.qfrc_passive[:7]
        return self._finish(env, tau)


EXPERTS: dict[str, type] = {
    "pendulum": PendulumExpert,
    "reacher": ReacherExpert,
    "pusher": PusherExpert,
    "fetch-reach": FetchReachExpert,
}
