"""Pictures of grasp quality with matplotlib (optional: ``pip install "pingrasp[plot]"``).

- :func:`plot_wrench_space`: the grasp wrench space the way papers draw it, as two 3-D slices of the
  6-D hull, forces at zero torque and (scaled) torques at zero force, each with the epsilon ball
  (for a force-closure grasp the slices of the L1 GWS contain the ball of radius epsilon about the
  origin; a grasp that is not force closure is drawn by its projections instead, which is said in the
  titles).
- :func:`plot_grasp`: one grasp's contacts with their friction cones (edges of the pyramids in
  use) and, given, the contact forces, in the object frame.
- :func:`plot_scores`: a batch at a glance: the distribution of epsilon over its force-closure grasps
  and its closure rate.

Both draw on a ``matplotlib.figure.Figure`` (no pyplot, no display needed) and return it;
``fig.savefig(path)`` writes the picture.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from ..analysis.batch import GraspScores
from ..analysis.closure import primitive_wrenches
from ..analysis.quality import ferrari_canny
from ..core.contact import Contact, check_contacts
from ..core.grasp import scale_torques
from ..core.scaling import TORQUE_SCALE_RULE
from ..errors import InvalidInputError, InvalidTypeError
from ..tolerances import ROUNDING

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["WrenchSlices", "plot_grasp", "plot_scores", "plot_wrench_space", "wrench_space_slices"]


def _figure() -> type[Figure]:
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - the test extra installs matplotlib
        raise InvalidInputError('plots need matplotlib: pip install "pingrasp[plot]"') from exc
    return Figure


@dataclass(frozen=True, eq=False)
class WrenchSlices:
    """The force and torque slices of a grasp's L1 wrench space (:func:`wrench_space_slices`).

    Attributes:
        forces: vertices of the force slice (torque = 0), or the forces' projection (p, 3) [N].
        torques: vertices of the torque slice (force = 0), or the scaled torques' projection
            (q, 3) [N].
        epsilon: the grasp's epsilon (0 when not force closure) [N].
        torque_scale: the torque scale of the wrench space [1/m].
        sliced: whether these are slices (force closure) or projections.
    """

    forces: np.ndarray
    torques: np.ndarray
    epsilon: float
    torque_scale: float
    sliced: bool


#: Edges of the inscribed pyramids that draw the exact cones' wrench space (within
#: :math:`1 - \cos(\pi / 16)`, 2 %, of it) [-].
DRAWN_EDGES = 16


def wrench_space_slices(
    contacts: Sequence[Contact],
    *,
    cone: str = "exact",
    cone_edges: int | None = None,
    torque_scale: float | str = TORQUE_SCALE_RULE,
    object_radius: float | None = None,
) -> WrenchSlices:
    """The force slice (torque = 0) and the torque slice (force = 0) of the L1 GWS.

    ``epsilon`` is :func:`~pingrasp.ferrari_canny`'s for ``cone``. The slices are polytopes: of
    the pyramids with ``cone="pyramid"`` (``cone_edges`` edges, default 8), and of the inscribed
    :data:`DRAWN_EDGES`-edge pyramids for the exact cones, whose curved set they draw to 2 %.
    When the grasp is not force closure the origin is not inside the hull, the slices may be empty,
    and the projections of the wrenches are returned instead (``sliced`` False).
    """
    contacts = check_contacts(contacts)
    quality = ferrari_canny(
        contacts,
        cone=cone,
        cone_edges=cone_edges,
        torque_scale=torque_scale,
        object_radius=object_radius,
    )
    scale = quality.torque_scale
    edges = DRAWN_EDGES if cone == "exact" else (cone_edges or 8)
    W = scale_torques(primitive_wrenches(contacts, cone_edges=edges), scale, False)
    if quality.epsilon <= 0.0:
        return WrenchSlices(W[:3].T, W[3:].T, 0.0, scale, False)
    equations = ConvexHull(W.T).equations  # a . w + b <= 0 inside
    slices = []
    for rows in (slice(0, 3), slice(3, 6)):  # keep those coordinates, set the others to 0
        halfspaces = np.hstack([equations[:, rows], equations[:, -1:]])
        try:
            vertices = HalfspaceIntersection(halfspaces, np.zeros(3)).intersections
        except QhullError:  # pragma: no cover - the origin is interior for force closure
            vertices = np.zeros((0, 3))
        slices.append(vertices)
    return WrenchSlices(slices[0], slices[1], quality.epsilon, scale, True)


def _draw_polytope(ax: Any, vertices: np.ndarray, colour: str) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if len(vertices) >= 4:
        try:
            hull = ConvexHull(vertices)
            ax.add_collection3d(
                Poly3DCollection(
                    vertices[hull.simplices],
                    alpha=0.12,
                    facecolor=colour,
                    edgecolor=colour,
                    linewidth=0.2,
                )
            )
        except QhullError:
            pass
    ax.scatter(*vertices.T, s=6, color=colour)


def _draw_ball(ax: Any, radius: float) -> None:
    u, v = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi : 12j]
    ax.plot_wireframe(
        radius * np.cos(u) * np.sin(v),
        radius * np.sin(u) * np.sin(v),
        radius * np.cos(v),
        color="red",
        linewidth=1.2,
    )


def plot_wrench_space(
    contacts: Sequence[Contact],
    *,
    cone: str = "exact",
    cone_edges: int | None = None,
    torque_scale: float | str = TORQUE_SCALE_RULE,
    object_radius: float | None = None,
    title: str | None = None,
) -> Figure:
    """The force and torque slices of a grasp's L1 wrench space with its epsilon ball.

    The torque scale follows :mod:`pingrasp.core.scaling`: give ``object_radius`` (a scene's
    :attr:`~pingrasp.Scene.object_radius`) for the scale every other result of that object uses;
    the title says which rule gave the scale.

    Returns:
        A ``matplotlib.figure.Figure`` with two 3-D panels.
    """
    figure = _figure()(figsize=(10, 5), dpi=100)
    space = wrench_space_slices(
        contacts,
        cone=cone,
        cone_edges=cone_edges,
        torque_scale=torque_scale,
        object_radius=object_radius,
    )
    forces, torques, epsilon, sliced = space.forces, space.torques, space.epsilon, space.sliced
    scale = space.torque_scale
    kind = "slice" if sliced else "projection (not force closure)"
    for index, (vertices, label, axes) in enumerate(
        (
            (forces, "force", ("f_x [N]", "f_y [N]", "f_z [N]")),
            (torques, "torque", ("s t_x [N]", "s t_y [N]", "s t_z [N]")),
        )
    ):
        ax = figure.add_subplot(1, 2, index + 1, projection="3d")
        _draw_polytope(ax, vertices, "tab:blue" if index == 0 else "tab:green")
        if sliced:
            _draw_ball(ax, epsilon)
        ax.scatter([0], [0], [0], color="black", s=10)
        ax.set_xlabel(axes[0])
        ax.set_ylabel(axes[1])
        ax.set_zlabel(axes[2])
        ax.set_title(f"{label} {kind}")
        limit = max(float(np.abs(vertices).max(initial=0.0)), epsilon, 1e-9) * 1.1
        ax.set_xlim(-limit, limit)
        ax.set_ylim(-limit, limit)
        ax.set_zlim(-limit, limit)
        ax.set_box_aspect((1, 1, 1))  # a ball looks round
    figure.suptitle(
        title
        or f"L1 grasp wrench space ({_cone_words(cone, cone_edges)}): epsilon = {epsilon:.4f} N\n"
        f"at torque scale {scale:.2f} 1/m ({_scale_rule(torque_scale, object_radius)}; red: the "
        "epsilon ball)",
        fontsize=10,
    )
    return figure


def _cone_words(cone: str, cone_edges: int | None) -> str:
    if cone == "exact":
        return f"exact cones, drawn with {DRAWN_EDGES}-edge pyramids"
    return f"{cone_edges or 8}-edge pyramids"


def _scale_rule(torque_scale: float | str, object_radius: float | None) -> str:
    """Which rule of :mod:`pingrasp.core.scaling` gave a plot's torque scale, in words."""
    if not isinstance(torque_scale, str):
        return "as given"
    if object_radius is not None:
        return "1 / object radius"
    return "1 / largest contact distance: pass object_radius= for the object's"


def plot_scores(scores: GraspScores, *, title: str | None = None) -> Figure:
    """A batch's epsilon distribution over its force-closure grasps, and its closure rate.

    Returns:
        A ``matplotlib.figure.Figure``.
    """
    if not isinstance(scores, GraspScores):
        raise InvalidTypeError("scores", "the GraspScores of score_grasps", scores)
    figure = _figure()(figsize=(8, 4), dpi=100)
    ax = figure.add_subplot(1, 2, 1)
    closure = scores.is_force_closure
    eps = scores.epsilon[closure & np.isfinite(scores.epsilon)]
    if len(eps):
        ax.hist(eps, bins=min(40, max(5, len(eps) // 5)), color="tab:blue")
    scales = scores.torque_scale[closure & np.isfinite(scores.epsilon)]
    if len(scales) and np.ptp(scales) <= ROUNDING * scales.max():
        ax.set_xlabel(f"epsilon (L1) [N], torque scale {scales[0]:.3g} 1/m")
    elif len(scales):  # each grasp measured at its own scale (no object radius was given)
        ax.set_xlabel(
            f"epsilon (L1) [N], each at its grasp's torque scale "
            f"({scales.min():.3g}-{scales.max():.3g} 1/m)",
            fontsize=8,
        )
    else:
        ax.set_xlabel("epsilon (L1) [N]")
    ax.set_ylabel("force-closure grasps")
    ax.set_title(f"epsilon of {len(eps)} force-closure grasps")
    ax2 = figure.add_subplot(1, 2, 2)
    statuses, counts = np.unique(scores.status, return_counts=True)
    ax2.bar(range(len(statuses)), counts, color="tab:green")
    ax2.set_xticks(
        range(len(statuses)), [str(s).replace("_", " ") for s in statuses], rotation=20, fontsize=8
    )
    rate = float(closure.mean()) if len(closure) else 0.0
    ax2.set_title(f"status: closure rate {rate:.1%} of {len(closure)}")
    figure.suptitle(title or "pingrasp score")
    figure.tight_layout()
    return figure


def plot_grasp(
    contacts: Sequence[Contact],
    forces: npt.ArrayLike | None = None,
    *,
    cone_edges: int = 8,
    length: float | None = None,
    title: str | None = None,
) -> Figure:
    """One grasp in the object frame: each contact's point, its friction pyramid (the edges in
    use, from the contact into the object as the forces point, ``length`` [m] long: default a
    third of the largest
    contact distance from the origin) and, given the stacked contact forces (contact coordinates,
    as :func:`~pingrasp.optimal_contact_forces` returns them), each force as an arrow into the
    object, the longest ``length`` long.

    Returns:
        A ``matplotlib.figure.Figure``.
    """
    from ..analysis._gauge import contact_edges

    contacts = check_contacts(contacts)
    figure = _figure()(figsize=(6, 5), dpi=100)
    ax = figure.add_subplot(1, 1, 1, projection="3d")
    points = np.array([c.point for c in contacts])
    size = float(np.linalg.norm(points, axis=1).max()) or 1.0
    length = size / 3 if length is None else length
    ax.scatter(*points.T, color="black", s=15)
    ax.scatter([0], [0], [0], color="grey", marker="x")
    vectors = []
    start = 0
    for c in contacts:
        edges = (
            c.oMc.rotation @ contact_edges(c, cone_edges)[:3] if c.m > 1 else c.oMc.rotation[:, 2:3]
        )
        for e in edges.T:  # the cone opens into the object, where the forces point
            tip = c.point + length * e / np.linalg.norm(e)
            ax.plot(*np.column_stack([c.point, tip]), color="teal", linewidth=0.8)
        if forces is not None:
            f = np.asarray(forces)[start : start + c.m]
            local = f[:3] if c.m > 1 else np.array([0.0, 0.0, f[0]])
            vectors.append((c.point, c.oMc.rotation @ local))
        start += c.m
    longest = max((float(np.linalg.norm(v)) for _, v in vectors), default=0.0)
    for point, v in vectors:
        if longest > 0:
            ax.quiver(*point, *(v * length / longest), color="magenta", linewidth=1.5)
    ax.set_xlim(-size, size)
    ax.set_ylim(-size, size)
    ax.set_zlim(-size, size)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title or "contacts, friction cones (teal) and forces (magenta)")
    return figure
