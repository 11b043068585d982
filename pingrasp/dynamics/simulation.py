"""Does the grasp hold? Time-stepping with Coulomb friction on Pinocchio 4's constraint solvers.

One step of :class:`ContactSimulator` (velocity level, impulses, semi-implicit Euler):

1. coal finds the contacts: every pair ``(a, b)`` closer than the margin gives the points of its
   contact patch (``coal.computeContactPatch``: four corners for a box face on a plane), each with
   its signed gap d [m] and a frame whose z is coal's normal, from body a into body b.
2. The free velocity, with a joint PD controller integrated implicitly (so a stiff controller
   cannot make the step unstable):

   .. math::

       \\tilde M = M + h K_d + h^2 K_p, \\qquad
       v_{free} = \\tilde M^{-1} \\big(M v + h(\\tau + K_p (q^* \\ominus q) - b(q, v) + \\tau_{ext})\\big).

3. One :class:`pinocchio.PointContactConstraintModel` per contact point (Coulomb cone of
   coefficient mu; with torsional friction, two per point, see ``torsion_mu``) and the Delassus
   matrix :math:`G = J \\tilde M^{-1} J^T`, with
   :math:`J = J_b - J_a` the relative velocity of the two bodies at the point, in the contact frame.
   Pinocchio's ADMM solver (or PGS) solves the nonlinear complementarity problem

   .. math::

       \\lambda \\in K_\\mu, \\quad \\sigma = G\\lambda + g, \\quad
       \\sigma + \\mu \\|\\sigma_T\\| e_z \\in K_\\mu^*, \\quad \\lambda^T \\sigma = 0, \\qquad
       g = J v_{free} + \\frac{1}{h}\\,[0, 0, \\bar d],

   for the contact impulses :math:`\\lambda` [N s] (on body b, in the contact frame); the gap term
   :math:`\\bar d = d` for an open gap (it may close in one step) and :math:`\\beta d` for a
   penetration (pushed out at the rate :math:`\\beta / h`). Then
   :math:`v^+ = v_{free} + \\tilde M^{-1} J^T \\lambda` and :math:`q^+ = q \\oplus h v^+`.

:func:`~pingrasp.dynamics.hold.simulate_hold` runs DexGraspBench's protocol on a hand and a free
object with it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import coal
import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._validation import as_array, check_friction, check_int, check_nonnegative, check_positive
from ..errors import InvalidInputError, InvalidTypeError, SimulationError
from ..tolerances import SIMULATION_TOL
from ._settings import solver_settings

__all__ = ["ContactSimulator", "SimContacts", "SimStep"]

_EZ = np.array([0.0, 0.0, 1.0])
_ADMM_RULES = (pin.ADMMUpdateRule.SPECTRAL, pin.ADMMUpdateRule.LINEAR, pin.ADMMUpdateRule.OSQP)


def _frame_with_z(point: np.ndarray, normal: np.ndarray) -> pin.SE3:
    """A frame at ``point`` whose z axis is the unit vector ``normal``."""
    rotation = pin.Quaternion.FromTwoVectors(_EZ, normal).matrix()
    return pin.SE3(rotation, point)


@dataclass(frozen=True, eq=False)
class SimContacts:
    """The contact points coal found at one configuration.

    Attributes:
        pairs: the index, in the simulator's ``pairs``, of each point's geometry pair.
        joints: (joint of body a, joint of body b) per point.
        frames: ``wMc`` per point: z along the normal from body a into body b.
        gaps: signed distance of the two surfaces at each point [m] (negative: penetration).
    """

    pairs: tuple[int, ...]
    joints: tuple[tuple[int, int], ...]
    frames: tuple[pin.SE3, ...]
    gaps: np.ndarray

    def __len__(self) -> int:
        return len(self.pairs)


@dataclass(frozen=True, eq=False)
class SimStep:
    """One step of :class:`ContactSimulator`.

    Attributes:
        q: configuration after the step [rad, m].
        v: velocity after the step [rad/s, m/s].
        contacts: the contacts the step used (found at the configuration before it).
        impulses: contact impulses :math:`\\lambda` (k, 3) on body b, in the contact frames
            [N s]; ``impulses / dt`` are the mean contact forces over the step [N].
        velocities: relative velocities :math:`\\sigma = J v^+` at the contacts (k, 3), contact
            frames [m/s] (tangential part: sliding).
        iterations: iterations of the contact solver (0 without contact).
        residuals: the solver's ``primal``, ``dual`` and ``complementarity`` residuals.
    """

    q: np.ndarray
    v: np.ndarray
    contacts: SimContacts
    impulses: np.ndarray
    velocities: np.ndarray
    iterations: int
    residuals: dict[str, float] = field(default_factory=dict)


class ContactSimulator:
    """Time-stepping of a Pinocchio model with frictional unilateral contacts (see the module).

    Args:
        model: the Pinocchio model (its ``gravity`` is used).
        collision_model: its coal geometry.
        pairs: geometry index pairs ``(a, b)`` that may touch; impulses act on b, normals point from
            a into b (put the pushing body, a finger or the ground, first).
        mu: Coulomb friction coefficient of every contact [-].
        torsion_mu: torsional friction of every contact [m] (MuJoCo's ``friction[1]``,
            MLS's soft finger): 0, point contacts; above 0 each contact point is two points of
            the same normal row at :math:`\\pm r x_c`, :math:`r` = torsion_mu / mu, whose
            tangential rows see the relative spin :math:`\\omega_n` about the normal (not the
            rolling, so no rolling resistance). Their free normal split bounds the contact's
            (force, torque about the normal) by :math:`\\|f_t\\|^2/\\mu^2 + \\tau_n^2 /
            \\mu_\\tau^2 \\le f_n^2` (MuJoCo's elliptic condim 4) for a force along
            :math:`x_c`, and by :math:`\\max(\\|f_t\\|/\\mu, |\\tau_n|/\\mu_\\tau) \\le f_n`
            along :math:`y_c`: the same pure-force and pure-torque limits, up to
            :math:`\\sqrt 2` more when both act.
        dt: time step [s].
        margin: contacts are taken within this distance [m] (coal's security margin).
        solver: ``"admm"`` (Pinocchio's ADMM) or ``"pgs"`` (projected Gauss-Seidel).
        tol: absolute and relative feasibility and complementarity tolerance of the solver.
        max_iterations: iteration limit of the solver.
        baumgarte: fraction of a penetration pushed out per step [-] (in [0, 1]).
        stiffness: joint PD stiffness :math:`K_p` per velocity coordinate (nv,) [N m/rad], or one
            number; 0 where there is no controller.
        damping: joint PD damping :math:`K_d` (nv,) [N m s/rad], or one number.

    Raises:
        InvalidInputError: a pair index out of range, a pair on one joint, a bad number.
    """

    def __init__(
        self,
        model: pin.Model,
        collision_model: pin.GeometryModel,
        pairs: Sequence[tuple[int, int]],
        *,
        mu: float = 0.6,
        torsion_mu: float = 0.0,
        dt: float = 2e-3,
        margin: float = 1e-3,
        solver: str = "admm",
        tol: float = SIMULATION_TOL,
        max_iterations: int = 2000,
        baumgarte: float = 0.2,
        stiffness: npt.ArrayLike = 0.0,
        damping: npt.ArrayLike = 0.0,
    ) -> None:
        if not isinstance(model, pin.Model):
            raise InvalidTypeError("model", "a pinocchio.Model", model)
        if not isinstance(collision_model, pin.GeometryModel):
            raise InvalidTypeError("collision_model", "a pinocchio.GeometryModel", collision_model)
        self.model = model
        self.data = model.createData()
        self.collision_model = collision_model
        self.geometry_data = pin.GeometryData(collision_model)
        self.mu = check_friction(mu, "mu")
        self.torsion_mu = check_friction(torsion_mu, "torsion_mu")
        if self.torsion_mu > 0.0 and self.mu == 0.0:
            raise InvalidInputError(
                f"torsion_mu = {self.torsion_mu!r} m needs mu > 0: the torsion is carried by "
                "tangential forces at a lever of torsion_mu / mu (set torsion_mu=0 for "
                "frictionless contacts)"
            )
        self.dt = check_positive(dt, "dt", "[s]")
        self.margin = check_positive(margin, "margin", "[m]")
        self.baumgarte = check_nonnegative(baumgarte, "baumgarte")
        if self.baumgarte > 1.0:
            raise InvalidInputError(f"baumgarte must be in [0, 1], got {self.baumgarte!r}")
        if solver not in ("admm", "pgs"):
            raise InvalidInputError(f"solver must be 'admm' or 'pgs', got {solver!r}")
        self.solver = solver
        self.tol = check_positive(tol, "tol")
        self.max_iterations = check_int(max_iterations, "max_iterations", 1)
        nv, ngeom = model.nv, len(collision_model.geometryObjects)
        self.stiffness = self._gains(stiffness, "stiffness", nv)
        self.damping = self._gains(damping, "damping", nv)
        checked = []
        for pair in pairs:
            if (
                not isinstance(pair, tuple | list)
                or len(pair) != 2
                or any(isinstance(i, bool) or not isinstance(i, int | np.integer) for i in pair)
            ):
                raise InvalidInputError(
                    f"each pair must be two geometry indices (a, b), got {pair!r}"
                )
            a, b = (int(i) for i in pair)
            if not (0 <= a < ngeom and 0 <= b < ngeom):
                raise InvalidInputError(
                    f"geometry pair {pair!r} is out of range: the model has {ngeom} geometries"
                )
            ja = collision_model.geometryObjects[a].parentJoint
            jb = collision_model.geometryObjects[b].parentJoint
            if ja == jb:
                raise InvalidInputError(
                    f"geometry pair {pair!r}: both geometries are on joint {ja}"
                )
            checked.append((a, b))
        self.pairs = tuple(checked)
        # Bounding spheres (centre in the geometry frame, radius): a pair farther apart than the
        # sum of its radii plus the margin cannot touch, and skips coal's narrow phase.
        self._spheres = []
        for g in collision_model.geometryObjects:
            g.geometry.computeLocalAABB()
            radius = float(g.geometry.aabb_radius)
            centre = np.array(g.geometry.aabb_center, dtype=float)
            self._spheres.append((centre, radius if np.isfinite(radius) else np.inf))
        self._request = coal.CollisionRequest()
        self._request.security_margin = self.margin
        self._request.num_max_contacts = 1
        self._patch_request = coal.ContactPatchRequest()
        self._distance_request = coal.DistanceRequest()
        self._meshes = [
            isinstance(g.geometry, coal.BVHModelBase) for g in collision_model.geometryObjects
        ]
        if solver == "admm":
            self._solver = pin.ADMMConstraintSolver()
            self._settings = pin.ADMMSolverSettings()
            # The spectral rho rule converges where the default (OSQP's) stalls: on a singular
            # Delassus matrix, e.g. a fingertip and its phalanx on one face. When it does not, the
            # linear rule, then OSQP's, are tried before giving up.
            self._settings.admm_update_rule = pin.ADMMUpdateRule.SPECTRAL
        else:
            self._solver = pin.PGSConstraintSolver()
            self._settings = pin.PGSSolverSettings()
        solver_settings(self._settings, self.tol, self.max_iterations)
        self._pgs = pin.PGSConstraintSolver()
        self._pgs_settings = solver_settings(
            pin.PGSSolverSettings(), self.tol, 4 * self.max_iterations
        )

    @staticmethod
    def _gains(value: npt.ArrayLike, name: str, nv: int) -> np.ndarray:
        array = np.asarray(as_array(value, (None,) if np.ndim(value) else (), name), dtype=float)
        gains = np.full(nv, float(array)) if array.ndim == 0 else as_array(array, (nv,), name)
        if np.any(gains < 0):
            raise InvalidInputError(f"{name} must be >= 0, got {gains!r}")
        return gains

    def _check_state(self, q: npt.ArrayLike, v: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        return as_array(q, (self.model.nq,), "q"), as_array(v, (self.model.nv,), "v")

    def _transform(self, geometry: int) -> coal.Transform3s:
        oMg = self.geometry_data.oMg[geometry]
        return coal.Transform3s(oMg.rotation, oMg.translation)

    def detect(self, q: npt.ArrayLike) -> SimContacts:
        """The contact points at q: coal's contact patch of every pair within the margin."""
        q = as_array(q, (self.model.nq,), "q")
        pin.forwardKinematics(self.model, self.data, q)
        return self._detect()

    def _detect(self) -> SimContacts:
        """The contacts at the configuration of ``self.data`` (kinematics already run)."""
        model, gmodel = self.model, self.collision_model
        pin.updateGeometryPlacements(model, self.data, gmodel, self.geometry_data)
        pairs, joints, frames, gaps = [], [], [], []
        oMg, spheres = self.geometry_data.oMg, self._spheres
        for k, (a, b) in enumerate(self.pairs):
            (ca, ra), (cb, rb) = spheres[a], spheres[b]
            if ra + rb < np.inf:
                apart = float(np.linalg.norm(oMg[a].act(ca) - oMg[b].act(cb))) - ra - rb
                if apart > self.margin:
                    continue
            ga, gb = gmodel.geometryObjects[a], gmodel.geometryObjects[b]
            ta, tb = self._transform(a), self._transform(b)
            found = (
                self._mesh_contact(ga.geometry, ta, gb.geometry, tb)
                if self._meshes[a] or self._meshes[b]
                else self._patch_contacts(ga.geometry, ta, gb.geometry, tb)
            )
            for point, normal, gap in found:
                pairs.append(k)
                joints.append((ga.parentJoint, gb.parentJoint))
                frames.append(_frame_with_z(point, normal))
                gaps.append(gap)
        return SimContacts(tuple(pairs), tuple(joints), tuple(frames), np.array(gaps))

    def _patch_contacts(
        self,
        shape_a: coal.CollisionGeometry,
        ta: coal.Transform3s,
        shape_b: coal.CollisionGeometry,
        tb: coal.Transform3s,
    ) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """Convex shapes: the points of coal's contact patch, with its normal (a into b)."""
        result = coal.CollisionResult()
        coal.collide(shape_a, ta, shape_b, tb, self._request, result)
        if not result.isCollision():
            return []
        patches = coal.ContactPatchResult(self._patch_request)
        coal.computeContactPatch(shape_a, ta, shape_b, tb, result, self._patch_request, patches)
        found = []
        for i in range(patches.numContactPatches()):
            patch = patches.getContactPatch(i)
            normal, gap = np.array(patch.getNormal()), float(patch.penetration_depth)
            found += [(np.array(patch.getPoint(j)), normal, gap) for j in range(patch.size())]
        return found

    def _mesh_contact(
        self,
        shape_a: coal.CollisionGeometry,
        ta: coal.Transform3s,
        shape_b: coal.CollisionGeometry,
        tb: coal.Transform3s,
    ) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """A triangle mesh (not convex): one point, between coal's witness points, with coal's
        distance normal (a into b; the patch normal of a mesh follows its triangles' winding)."""
        result = coal.DistanceResult()
        gap = coal.distance(shape_a, ta, shape_b, tb, self._distance_request, result)
        if gap > self.margin:
            return []
        normal = np.array(result.normal, dtype=float)
        norm = float(np.linalg.norm(normal))
        if not norm > 0.0:  # pragma: no cover - coal gives a normal for every pair it measures
            return []
        point = 0.5 * (np.array(result.getNearestPoint1()) + np.array(result.getNearestPoint2()))
        return [(point, normal / norm, float(gap))]

    def generalized_force(self, joint: int, force: npt.ArrayLike) -> np.ndarray:
        """The generalized force (nv,) of a force [N] in the world frame applied at the centre of
        mass of the body of ``joint``, at the configuration of the last step or :meth:`detect`
        (to apply one during a step, pass it to :meth:`step` as ``body_forces``)."""
        return self._generalized_force(joint, as_array(force, (3,), "force"))

    def _generalized_force(self, joint: int, force: np.ndarray) -> np.ndarray:
        """:meth:`generalized_force` on checked input, from ``self.data`` as it is."""
        data = self.data
        com = data.oMi[joint].act(self.model.inertias[joint].lever)
        local = data.oMi[joint].actInv(pin.Force(force, np.cross(com, force)))
        J = pin.getJointJacobian(self.model, data, joint, pin.LOCAL)
        return J.T @ local.vector

    def step(
        self,
        q: npt.ArrayLike,
        v: npt.ArrayLike,
        tau: npt.ArrayLike | None = None,
        *,
        q_target: npt.ArrayLike | None = None,
        tau_ext: npt.ArrayLike | None = None,
        body_forces: Sequence[tuple[int, npt.ArrayLike]] = (),
        contacts: SimContacts | None = None,
    ) -> SimStep:
        """Advance one step of ``dt`` from (q, v).

        Args:
            q: configuration (nq,); v: velocity (nv,).
            tau: joint torques (nv,) [N m], zero by default (none on a free-flyer).
            q_target: the PD controller's target configuration (nq,), q by default.
            tau_ext: other generalized forces (nv,), e.g. :meth:`generalized_force`.
            body_forces: ``(joint, force)`` pairs: a force [N] in the world frame at the centre
                of mass of the joint's body, turned into generalized forces at q (the kinematics
                of the step serve, no second pass).
            contacts: use these contacts instead of detecting them at q (e.g. with their gaps
                set to 0, to compare with a bilateral solution).

        Raises:
            SimulationError: the solver did not converge, or the state is no longer finite.
        """
        model, data, h = self.model, self.data, self.dt
        q, v = self._check_state(q, v)
        tau = np.zeros(model.nv) if tau is None else as_array(tau, (model.nv,), "tau")
        force = tau.copy()
        if tau_ext is not None:
            force += as_array(tau_ext, (model.nv,), "tau_ext")
        if q_target is not None:
            target = as_array(q_target, (model.nq,), "q_target")
            force += self.stiffness * pin.difference(model, q, target)
        pin.computeJointJacobians(model, data, q)
        for joint, body_force in body_forces:
            force += self._generalized_force(joint, as_array(body_force, (3,), "body force"))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        b = pin.nle(model, data, q, v)
        M_implicit = M + np.diag(h * self.damping + h * h * self.stiffness)
        factor = np.linalg.cholesky(M_implicit)
        v_free = _cho_solve(factor, M @ v + h * (force - b))
        if contacts is None:
            contacts = self._detect()
        elif not isinstance(contacts, SimContacts):
            raise InvalidTypeError("contacts", "SimContacts (from detect)", contacts)
        k = len(contacts)
        residuals: dict[str, float]
        if k == 0:
            v_next, impulses, velocities, iterations, residuals = (
                v_free,
                np.zeros((0, 3)),
                np.zeros((0, 3)),
                0,
                {},
            )
        else:
            v_next, impulses, velocities, iterations, residuals = self._solve_contacts(
                contacts, factor, v_free
            )
        if not (np.all(np.isfinite(v_next))):
            raise SimulationError("the velocity is no longer finite: use a smaller dt", 0.0, h)
        q_next = pin.integrate(model, q, h * v_next)
        return SimStep(q_next, v_next, contacts, impulses, velocities, iterations, residuals)

    def _solve_contacts(
        self, contacts: SimContacts, factor: np.ndarray, v_free: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, dict[str, float]]:
        model, data, h = self.model, self.data, self.dt
        cmodels = pin.StdVec_ConstraintModel()
        cdatas = pin.StdVec_ConstraintData()
        rows = []
        lever = self.torsion_mu / self.mu if self.torsion_mu > 0.0 else 0.0
        for (ja, jb), wMc in zip(contacts.joints, contacts.frames, strict=True):
            point = pin.PointContactConstraintModel(
                model, ja, data.oMi[ja].actInv(wMc), jb, data.oMi[jb].actInv(wMc)
            )
            point.setFriction(self.mu)
            cmodel = pin.ConstraintModel(point)
            cdata = cmodel.createData()
            cmodel.calc(model, data, cdata)
            # J: the velocity of b relative to a at the point, in the contact frame.
            jacobian = cmodel.jacobian(model, data, cdata)
            if not lever:
                rows.append(jacobian)
                cmodels.append(cmodel)
                cdatas.append(cdata)
                continue
            # The spin of b relative to a about the normal, omega_n = z^T (J_w,b - J_w,a) v,
            # moves the points +-r x_c along y_c by +-r omega_n.
            spin = wMc.rotation[:, 2] @ (
                pin.getJointJacobian(model, data, jb, pin.LOCAL_WORLD_ALIGNED)[3:]
                - pin.getJointJacobian(model, data, ja, pin.LOCAL_WORLD_ALIGNED)[3:]
            )
            for side in (1.0, -1.0):
                if side < 0.0:
                    cmodel = pin.ConstraintModel(point)
                    cdata = cmodel.createData()
                    cmodel.calc(model, data, cdata)
                shifted = jacobian.copy()
                shifted[1] += side * lever * spin
                rows.append(shifted)
                cmodels.append(cmodel)
                cdatas.append(cdata)
        J = np.vstack(rows)
        MinvJT = _cho_solve(factor, J.T)
        G = J @ MinvJT
        G = 0.5 * (G + G.T)
        g = J @ v_free
        gaps = np.repeat(contacts.gaps, 2) if lever else contacts.gaps
        g[2::3] += np.where(gaps > 0.0, gaps, self.baumgarte * gaps) / h
        if self.solver == "admm":
            for rule in _ADMM_RULES:
                self._settings.admm_update_rule = rule
                result = pin.ADMMSolverResult()
                # ADMM changes the Delassus operator it is given: a fresh one per attempt.
                self._solver.solve(
                    pin.DelassusOperatorDense(G), g, cmodels, cdatas, self._settings, result
                )
                if result.converged:
                    break
            else:
                # ADMM can stall near 1e-5 on a singular Delassus matrix (many contacts on few
                # links); projected Gauss-Seidel, slower per digit, does not stall there.
                fallback = pin.PGSSolverResult()
                self._pgs.solve(
                    pin.DelassusOperatorDense(G), g, cmodels, cdatas, self._pgs_settings, fallback
                )
                if fallback.converged:
                    result = fallback
        else:
            result = pin.PGSSolverResult()
            self._solver.solve(
                pin.DelassusOperatorDense(G), g, cmodels, cdatas, self._settings, result
            )
        residuals = {
            "primal": float(result.primal_feasibility),
            "dual": float(result.dual_feasibility),
            "complementarity": float(result.complementarity),
        }
        if not result.converged:
            raise SimulationError(
                f"the {self.solver.upper()} contact solver did not converge in "
                f"{result.iterations} iterations on {len(contacts)} contact points (ADMM: with each of "
                "its rho rules, then PGS); raise max_iterations or loosen tol",
                0.0,
                h,
                residuals,
            )
        impulses = np.array(result.retrieveConstraintImpulses())
        v_next = v_free + MinvJT @ impulses
        velocities = (G @ impulses + g).reshape(-1, 3)
        impulses = impulses.reshape(-1, 3)
        if lever:
            # Per contact point: the two points' impulses summed, their velocities averaged
            # (the spin terms cancel: the relative velocity at the point itself).
            impulses = impulses[0::2] + impulses[1::2]
            velocities = 0.5 * (velocities[0::2] + velocities[1::2])
        return v_next, impulses, velocities, int(result.iterations), residuals


def _cho_solve(factor: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve :math:`L L^T x = rhs` with the lower Cholesky factor L."""
    import scipy.linalg

    return scipy.linalg.cho_solve((factor, True), rhs)
