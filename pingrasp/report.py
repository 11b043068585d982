"""One grasp of a hand, analysed end to end: the pipeline the demo, ``pingrasp analyze`` and the
viewer's overlay show, as a library call.

:func:`analyze_grasp` takes a scene and a closed :class:`~pingrasp.HandGrasp` and returns a
:class:`GraspReport`: the grasp map's rank (MLS §5.2), force closure with its margin (§5.3),
epsilon at the object's torque scale (:mod:`pingrasp.core.scaling`), the smallest contact forces
that hold the object's weight (§5.4), and a check of those forces with Pinocchio's contact
dynamics (:mod:`pingrasp.dynamics.grasp_dynamics`): with the hand's torques
:math:`\\tau = C + J_h^T f^\\star`, the constrained accelerations must vanish and the contact
forces equal :math:`f^\\star`. Formatting (text, JSON, HTML) is the caller's; :meth:`GraspReport.to_dict`
is the JSON the command line prints.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._validation import check_choice, check_friction, check_nonnegative
from .analysis.closure import CONES, ClosureResult, force_closure
from .analysis.forces import ForceResult, optimal_contact_forces
from .analysis.quality import EpsilonResult, ferrari_canny
from .core.contact import ContactModel
from .core.grasp import grasp_map
from .errors import InvalidTypeError
from .scene.scene import Scene
from .scene.state import HandGrasp

__all__ = ["CONE_WORDS", "DynamicsCheck", "GraspReport", "analyze_grasp"]

#: How the outputs (the report's page, the CLI's text) name each kind of cone.
CONE_WORDS = {"exact": "exact cones", "pyramid": "8-edge pyramids"}


@dataclass(frozen=True)
class DynamicsCheck:
    """Pinocchio's contact dynamics with the holding forces' torques.

    Attributes:
        max_acceleration: the largest joint or object acceleration [rad/s^2, m/s^2] (0 when the
            forces hold the object still); NaN when skipped.
        max_force_difference: the largest difference between Pinocchio's contact forces and the
            optimal ones [N]; NaN when skipped.
        skipped: why the check did not run (None when it ran): statically indeterminate contacts
            (no unique rigid-contact solution), or an object fixed in the world (a scene loaded
            without ``free_object=True``).
    """

    max_acceleration: float
    max_force_difference: float
    skipped: str | None = None


@dataclass(frozen=True, eq=False)
class GraspReport:
    """A hand grasp analysed end to end (:func:`analyze_grasp`).

    Attributes:
        scene: the scene (hand and object).
        grasp: the closed grasp (configuration, contacts, which finger touches what).
        mu: the Coulomb friction coefficient the grasp was closed with [-].
        contact_model: its contact model.
        torsion_mu: its torsional friction coefficient [m].
        cone: the friction cones of closure and epsilon, ``"exact"`` (the Coulomb cones) or
            ``"pyramid"`` (the inscribed 8-edge pyramids).
        closure: force closure, None when nothing touches.
        grasp_map_rank: rank of the grasp map G, None when nothing touches.
        epsilon: the L1 epsilon at the object's torque scale (1 / its radius), None when nothing
            touches.
        holding: the smallest forces in the cones that hold the object's weight (gravity along
            the hand's -z), None when nothing touches.
        dynamics: the check of those forces with Pinocchio, None when they do not exist or the
            contacts are not point contacts with friction.
    """

    scene: Scene
    grasp: HandGrasp
    mu: float
    contact_model: ContactModel
    torsion_mu: float
    cone: str
    closure: ClosureResult | None
    grasp_map_rank: int | None
    epsilon: EpsilonResult | None
    holding: ForceResult | None
    dynamics: DynamicsCheck | None

    @property
    def touches(self) -> bool:
        """Whether any link touches the object."""
        return bool(self.grasp.contacts)

    @property
    def status(self) -> str:
        """The closure status, or ``"no contact"``."""
        return "no contact" if self.closure is None else self.closure.status

    @property
    def holding_forces(self) -> np.ndarray | None:
        """The stacked holding forces (contact coordinates) [N, N m], None when none exist."""
        if self.holding is None or not self.holding.feasible:
            return None
        return self.holding.forces

    def to_html(self) -> str:
        """The report's scene as one self-contained HTML page (:mod:`pingrasp.viz.viewer`): the
        hand, the object, contacts, cones and holding forces, a panel with the verdict, epsilon
        (with its torque scale), the holding forces and mu, and the wrench-space inset. A meshcat
        server runs on 127.0.0.1 for the export only."""
        from .viz.viewer import GraspViewer

        report = self.to_dict()
        info = {
            "scene": f"{report['hand']} hand on the {report['object']}",
            "force closure": (
                f"{'yes' if report.get('force_closure') else 'no'} ({report.get('status')})"
            ),
            "mu": report["mu"],
        }
        if "epsilon" in report:
            info["epsilon"] = (
                f"{report['epsilon']:.4f} N (L1, {CONE_WORDS[self.cone]}, torque scale "
                f"{report['torque_scale']:.1f} 1/m)"
            )
        if report.get("forces") is not None:
            info["holding forces"] = (
                f"|f| = {float(np.linalg.norm(report['forces'])):.3f} N against "
                f"{report['object_mass'] * 1e3:.0f} g"
            )
        with GraspViewer(self.scene) as viewer:
            viewer.show(self.grasp.q, self.grasp.contacts, self.holding_forces, info=info)
            return viewer.static_html()

    def to_dict(self) -> dict[str, Any]:
        """The report as JSON-ready values (the keys ``pingrasp analyze --json`` prints)."""
        grasp, scene = self.grasp, self.scene
        sc = grasp.scene_contacts
        out: dict[str, Any] = {
            "object": scene.object_name,
            "hand": scene.hand.name,
            "object_geometry": scene.object_geometry,
            "q": grasp.q.tolist(),
            "contacts": [
                {"finger": f, "link": link, "point": c.point.tolist(), "normal": c.normal.tolist()}
                for f, link, c in zip(sc.fingers, sc.links, grasp.contacts, strict=True)
            ],
            "fingers": grasp.finger_status,
            "missed": list(grasp.missed),
            "blocked": list(grasp.blocked),
            "mu": self.mu,
            "torsion_mu": self.torsion_mu,
            "model": self.contact_model.value,
            "cone": self.cone,
        }
        if self.closure is None or self.epsilon is None or self.holding is None:
            out.update(force_closure=False, status="no contact")
            return out
        wrench_basis_columns = sum(c.m for c in grasp.contacts)  # G is 6 x sum of m_i
        unresisted = self.closure.unresisted_wrench
        out.update(
            grasp_map_shape=[6, wrench_basis_columns],
            grasp_map_rank=self.grasp_map_rank,
            force_closure=self.closure.is_force_closure,
            status=self.closure.status,
            margin=self.closure.margin,
            unresisted_wrench=None if unresisted is None else unresisted.tolist(),
            epsilon=self.epsilon.epsilon,
            torque_scale=self.epsilon.torque_scale,
            object_mass=scene.object_inertia.mass,
            holds_weight=self.holding.feasible,
            forces=self.holding.forces.tolist() if self.holding.feasible else None,
            contact_forces=None,
        )
        if self.holding.feasible:
            # The same forces labelled: per contact, in its contact frame (z the inward normal).
            labelled, start = [], 0
            for finger, link, contact in zip(sc.fingers, sc.links, grasp.contacts, strict=True):
                labelled.append(
                    {
                        "finger": finger,
                        "link": link,
                        "frame": "contact (z inward normal)",
                        "force": self.holding.forces[start : start + contact.m].tolist(),
                    }
                )
                start += contact.m
            out["contact_forces"] = labelled
        if self.dynamics is not None:
            if self.dynamics.skipped is not None:
                out["static_check"] = {"skipped": self.dynamics.skipped}
            else:
                out["static_check"] = {
                    "max_acceleration": self.dynamics.max_acceleration,
                    "max_force_difference": self.dynamics.max_force_difference,
                }
        return out


def analyze_grasp(
    scene: Scene,
    grasp: HandGrasp,
    *,
    mu: float | None = None,
    contact_model: ContactModel | str | None = None,
    torsion_mu: float | None = None,
    cone: str = "exact",
    progress: Callable[[str], None] | None = None,
) -> GraspReport:
    """Analyse a closed grasp of ``scene``'s hand (module docstring).

    Args:
        scene: the scene the grasp was closed in.
        grasp: a :class:`~pingrasp.HandGrasp` (from :meth:`~pingrasp.Scene.close_hand`).
        mu, model, torsion_mu: the contact settings the grasp was closed with, for the report;
            each defaults to its contacts' (or, when nothing touches, to ``close_hand``'s).
        cone: the friction cones of closure and epsilon: ``"exact"`` (the Coulomb cones) or
            ``"pyramid"`` (inscribed 8-edge pyramids), as in :func:`~pingrasp.force_closure`.
        progress: called with a short description before each stage (grasp map and closure,
            epsilon and forces, the dynamics check).

    Raises:
        InvalidTypeError: ``scene`` is not a Scene or ``grasp`` not a HandGrasp.
    """
    if not isinstance(scene, Scene):
        raise InvalidTypeError("scene", "a Scene (pingrasp.load_scene)", scene)
    if not isinstance(grasp, HandGrasp):
        raise InvalidTypeError("grasp", "a HandGrasp (Scene.close_hand)", grasp)
    say = progress or (lambda what: None)
    first = grasp.contacts[0] if grasp.contacts else None
    settings = (
        check_friction(first.mu if mu is None and first else 0.5 if mu is None else mu, "mu"),
        ContactModel.parse(
            (first.contact_model if first else ContactModel.POINT_FRICTION)
            if contact_model is None
            else contact_model
        ),
        check_nonnegative(
            (first.torsion_mu if first else 0.0) if torsion_mu is None else torsion_mu,
            "torsion_mu",
        ),
        check_choice(cone, "cone", CONES),
    )
    if not grasp.contacts:
        return GraspReport(scene, grasp, *settings, None, None, None, None, None)
    say(f"grasp map and force closure (the {CONE_WORDS[cone]})")
    G = grasp_map(grasp.contacts)
    closure = force_closure(grasp.contacts, cone=cone)
    say("epsilon and optimal forces against gravity")
    epsilon = ferrari_canny(grasp.contacts, cone=cone, object_radius=scene.object_radius)
    holding = optimal_contact_forces(grasp.contacts, scene.gravity_wrench(grasp.q))
    say("dynamics check against Pinocchio's contact dynamics")
    dynamics = _dynamics_check(scene, grasp, G, holding) if holding.feasible else None
    rank = int(np.linalg.matrix_rank(G))
    return GraspReport(scene, grasp, *settings, closure, rank, epsilon, holding, dynamics)


def _dynamics_check(
    scene: Scene, grasp: HandGrasp, G: np.ndarray, holding: ForceResult
) -> DynamicsCheck | None:
    """The check, its reason for skipping, or None for contacts other than point contacts with
    friction (Pinocchio's point-contact model is what it compares with)."""
    from .dynamics.grasp_dynamics import holding_torques, pinocchio_contact_dynamics

    if not scene.free_object:
        return DynamicsCheck(
            np.nan, np.nan, "the object is fixed (load_scene(..., free_object=True) checks it)"
        )
    constraints = np.hstack([scene.hand_jacobian(grasp.q, grasp), -G.T])
    if np.linalg.matrix_rank(constraints) != constraints.shape[0]:
        # More contact constraints than the hand and object can move against: the contact forces
        # are statically indeterminate, and rigid contact dynamics has no unique solution.
        return DynamicsCheck(np.nan, np.nan, "statically indeterminate contacts")
    if not all(c.contact_model is ContactModel.POINT_FRICTION for c in grasp.contacts):
        return None
    tau = holding_torques(scene, grasp.q, grasp, holding.forces)
    still = pinocchio_contact_dynamics(scene, grasp.q, np.zeros(scene.model.nv), tau, grasp)
    return DynamicsCheck(
        float(max(np.abs(still.qddot).max(), np.abs(still.object_acceleration).max())),
        float(np.abs(still.forces - holding.forces).max()),
    )
