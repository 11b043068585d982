"""Hand-object dynamics (MLS §6.2), checked against Pinocchio's constrained dynamics.

The grasp's equations of motion and its contact constraint as one KKT system
(:func:`grasp_dynamics`), the same from Pinocchio's legacy ``constraintDynamics``
(:func:`pinocchio_contact_dynamics`) and from Pinocchio 4's constraint API
(:func:`pinocchio_constraint_dynamics`), and the torques that hold a grasp still
(:func:`holding_torques`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .._kkt import solve_kkt
from .._validation import as_array, check_positive
from ..core.contact import basis_rows
from ..core.grasp import grasp_map
from ..errors import DynamicsError, InvalidInputError
from ..scene.scene import HandGrasp, Scene, SceneContacts
from ..tolerances import DYNAMICS_PROXIMAL_TOL, DYNAMICS_TOL
from ._settings import solver_settings

__all__ = [
    "GraspDynamics",
    "grasp_dynamics",
    "holding_torques",
    "pinocchio_constraint_dynamics",
    "pinocchio_contact_dynamics",
]


# --- Hand-object dynamics (MLS §6.2) ---------------------------------------------------------


@dataclass(frozen=True, eq=False)
class GraspDynamics:
    """Accelerations and contact forces of a grasped, free-floating object.

    Attributes:
        qddot: hand joint accelerations (nv_hand,) [rad/s^2].
        object_acceleration: the object's body acceleration :math:`\\dot V_o` in the object frame,
            :math:`[\\dot v; \\dot\\omega]` (6,) [m/s^2, rad/s^2].
        forces: contact forces f of the fingers on the object, stacked (contact coordinates) [N].
    """

    qddot: np.ndarray
    object_acceleration: np.ndarray
    forces: np.ndarray


def _contact_placements(
    scene: Scene, q: np.ndarray, contacts: SceneContacts
) -> list[tuple[int, pin.SE3, int, pin.SE3]]:
    """For each contact: (link joint, link-joint placement, object joint, object-joint placement)
    of the contact frame (both coincide with wMc at q)."""
    model = scene.model
    state = scene.at(q)
    object_joint = model.frames[scene.frame_id(scene.object_frame)].parentJoint
    out = []
    for link_joint, contact in zip(contacts.joints, contacts.contacts, strict=True):
        wMc = state.wMo * contact.oMc
        out.append(
            (
                link_joint,
                state.data.oMi[link_joint].inverse() * wMc,
                object_joint,
                state.data.oMi[object_joint].inverse() * wMc,
            )
        )
    return out


def _check_grasp_state(
    scene: Scene, q: npt.ArrayLike, v: npt.ArrayLike, tau: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if not scene.free_object:
        raise InvalidInputError(
            "grasp dynamics need a free-floating object: load_scene(..., free_object=True)"
        )
    model = scene.model
    q = as_array(q, (model.nq,), "q")
    v = as_array(v, (model.nv,), "v")
    tau = as_array(tau, (model.nv - 6,), "tau")
    return q, v, np.concatenate([tau, np.zeros(6)])


def grasp_dynamics(
    scene: Scene,
    q: npt.ArrayLike,
    v: npt.ArrayLike,
    tau: npt.ArrayLike,
    contacts: SceneContacts | HandGrasp,
) -> GraspDynamics:
    """Solve the grasp's equations of motion and contact constraint as one KKT system (MLS §6.2).

    .. math::

        M_h \\ddot q + C_h = \\tau - J_h^T f, \\qquad M_o \\dot V_o + C_o = G f + F_{ext}, \\qquad
        J_h \\ddot q + \\dot J_h \\dot q = G^T \\dot V_o + \\dot G^T V_o,

    the last from differentiating the grasp constraint :math:`J_h \\dot q = G^T V_o` (the contacts
    stick). :math:`M`, :math:`C` and the gravity part of :math:`F_{ext}` come from Pinocchio
    (``crba``, ``nle``); :math:`J_h` from :meth:`~pingrasp.scene.scene.Scene.hand_jacobian` and G from
    :func:`~pingrasp.grasp_map`; the velocity terms are the relative classical acceleration of the
    finger and object points at each contact.

    Args:
        scene: a scene with ``free_object=True``.
        q: configuration (nq,); v: velocity (nv,), the object's part its body twist.
        tau: hand joint torques (nv - 6,) [N m].
        contacts: :class:`~pingrasp.scene.scene.SceneContacts` or :class:`~pingrasp.scene.scene.HandGrasp`.
    """

    if isinstance(contacts, HandGrasp):
        contacts = contacts.scene_contacts
    q, v, tau_full = _check_grasp_state(scene, q, v, tau)
    model, data = scene.model, scene.model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    b = pin.nle(model, data, q, v)
    J_h = scene.hand_jacobian(q, contacts)
    G = grasp_map(contacts.contacts)
    J = J_h.copy()
    J[:, -6:] = -G.T
    # Velocity terms: relative classical acceleration of the two contact points, in contact frames.
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    drift = []

    for (jf, fMc, jo, oMc), contact in zip(
        _contact_placements(scene, q, contacts), contacts.contacts, strict=True
    ):
        relative = np.zeros(6)
        for joint, placement, sign in ((jf, fMc, 1.0), (jo, oMc, -1.0)):
            vel = placement.actInv(data.v[joint])
            acc = placement.actInv(data.a[joint])
            relative[:3] += sign * (acc.linear + np.cross(vel.angular, vel.linear))
            relative[3:] += sign * acc.angular
        drift.append(relative[list(basis_rows(contact.contact_model))])
    a, f = solve_kkt(M, J, tau_full - b, -np.concatenate(drift))
    return GraspDynamics(a[:-6], a[-6:], f)


def pinocchio_contact_dynamics(
    scene: Scene,
    q: npt.ArrayLike,
    v: npt.ArrayLike,
    tau: npt.ArrayLike,
    contacts: SceneContacts | HandGrasp,
) -> GraspDynamics:
    """The same motion from Pinocchio's ``constraintDynamics`` with a 3-D point contact
    (``RigidConstraintModel(CONTACT_3D, ..., LOCAL)``) between each touching link and the object.

    Pinocchio's ``contact_force`` is the force on the finger link (joint 1), so f is its opposite.
    Point contacts with friction only (Pinocchio's 3-D contact).
    """

    if isinstance(contacts, HandGrasp):
        contacts = contacts.scene_contacts
    q, v, tau_full = _check_grasp_state(scene, q, v, tau)
    if any(c.contact_model.m != 3 for c in contacts.contacts):
        raise InvalidInputError("Pinocchio's 3-D contact models point contacts with friction only")
    model, data = scene.model, scene.model.createData()
    models = pin.StdVec_RigidConstraintModel()
    for jf, fMc, jo, oMc in _contact_placements(scene, q, contacts):
        models.append(
            pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, jf, fMc, jo, oMc, pin.LOCAL)
        )
    datas = pin.StdVec_RigidConstraintData()
    for constraint in models:
        datas.append(constraint.createData())
    pin.initConstraintDynamics(model, data, models, datas)
    a = pin.constraintDynamics(
        model,
        data,
        q,
        v,
        tau_full,
        models,
        datas,
        pin.ProximalSettings(DYNAMICS_PROXIMAL_TOL, 0.0, 1),
    )
    forces = -np.concatenate([d.contact_force.linear for d in datas])
    return GraspDynamics(np.array(a[:-6]), np.array(a[-6:]), forces)


def pinocchio_constraint_dynamics(
    scene: Scene,
    q: npt.ArrayLike,
    v: npt.ArrayLike,
    tau: npt.ArrayLike,
    contacts: SceneContacts | HandGrasp,
    *,
    tol: float = DYNAMICS_TOL,
) -> GraspDynamics:
    """The same motion from Pinocchio 4's constraint API: a bilateral
    ``PointAnchorConstraintModel`` per contact, solved by ``ADMMConstraintSolver``.

    With :math:`J = J_{object} - J_{finger}` from the constraint models (contact frames), the
    Delassus matrix :math:`G = J M^{-1} J^T` and the drift :math:`\\gamma` that ``calc`` leaves in
    ``constraint_acceleration_error`` after kinematics at zero joint acceleration, ADMM finds the
    forces on the object with :math:`G f + J M^{-1}(\\tau - b) + \\gamma = 0`; then
    :math:`\\ddot q = M^{-1}(\\tau - b + J^T f)`.

    Where the contacts stick (:math:`J v = 0`, the case of a grasp) it equals
    :func:`grasp_dynamics` and :func:`pinocchio_contact_dynamics`. Where they slide, Pinocchio 4's
    anchor constraint differentiates the relative velocity in its own constraint frame, not as the
    relative classical acceleration of the legacy 3-D contact, and the velocity terms differ.

    Args:
        tol: the ADMM feasibility tolerance.

    Raises:
        DynamicsError: ADMM did not converge (its residuals are in the message).
    """

    if isinstance(contacts, HandGrasp):
        contacts = contacts.scene_contacts
    q, v, tau_full = _check_grasp_state(scene, q, v, tau)
    tol = check_positive(tol, "tol")
    model, data = scene.model, scene.model.createData()
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, q)
    models, datas = pin.StdVec_ConstraintModel(), pin.StdVec_ConstraintData()
    rows, bias = [], []
    for jf, fMc, jo, oMc in _contact_placements(scene, q, contacts):
        constraint = pin.ConstraintModel(pin.PointAnchorConstraintModel(model, jf, fMc, jo, oMc))
        cdata = constraint.createData()
        constraint.calc(model, data, cdata)
        rows.append(constraint.jacobian(model, data, cdata))
        bias.append(np.array(cdata.extract().constraint_acceleration_error))
        models.append(constraint)
        datas.append(cdata)
    J = np.vstack(rows)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    b = pin.nle(model, data, q, v)
    free = np.linalg.solve(M, tau_full - b)
    MinvJT = np.linalg.solve(M, J.T)
    G = J @ MinvJT
    settings = solver_settings(pin.ADMMSolverSettings(), tol, 10_000)
    result = pin.ADMMSolverResult()
    pin.ADMMConstraintSolver().solve(
        pin.DelassusOperatorDense(0.5 * (G + G.T)),
        J @ free + np.concatenate(bias),
        models,
        datas,
        settings,
        result,
    )
    if not result.converged:
        raise DynamicsError(
            f"Pinocchio's ADMM did not converge in {result.iterations} iterations (primal "
            f"residual {result.primal_feasibility:.3g}, dual {result.dual_feasibility:.3g}); "
            "loosen tol"
        )
    forces = np.array(result.retrieveConstraintImpulses())
    a = free + MinvJT @ forces
    return GraspDynamics(a[:-6], a[-6:], forces)


def holding_torques(
    scene: Scene, q: npt.ArrayLike, contacts: SceneContacts | HandGrasp, forces: npt.ArrayLike
) -> np.ndarray:
    """The hand torques that hold a grasp still with contact forces f (static case of MLS §6.2).

    .. math::

        \\tau = C_h(q, 0) + J_h^T f,

    with :math:`C_h(q, 0)` the hand's gravity torques (Pinocchio's ``nle`` at zero velocity). With f
    balancing the object's weight (:func:`~pingrasp.optimal_contact_forces` of
    :meth:`~pingrasp.scene.scene.Scene.gravity_wrench`), nothing accelerates.

    Returns:
        Shape (nv - 6,) for a free object (nv otherwise) [N m].
    """

    if isinstance(contacts, HandGrasp):
        contacts = contacts.scene_contacts
    model = scene.model
    q = as_array(q, (model.nq,), "q")
    hand = model.nv - (6 if scene.free_object else 0)
    J = scene.hand_jacobian(q, contacts)
    forces = as_array(forces, (J.shape[0],), "forces")
    gravity = pin.nle(model, model.createData(), q, np.zeros(model.nv))
    return (gravity + J.T @ forces)[:hand]
