"""The exceptions of pingrasp.

Every error the package raises on purpose derives from :class:`PingraspError`, so a caller can catch
them all at once. Errors about bad input also derive from :class:`ValueError` (or :class:`TypeError`
for an argument of the wrong kind), so code written against the standard exceptions keeps working.
Each error says what was wrong and how to fix it, and keeps the offending values as attributes.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

__all__ = [
    "CommandError",
    "DynamicsError",
    "EmptyGraspError",
    "FrameNotFoundError",
    "GraspFileError",
    "HullError",
    "InvalidFrictionError",
    "InvalidInputError",
    "InvalidNormalError",
    "InvalidPoseError",
    "InvalidTypeError",
    "ModelError",
    "NonFiniteError",
    "NotOnSurfaceError",
    "NotPlanarError",
    "PenetrationError",
    "PingraspError",
    "ShapeError",
    "SimulationError",
    "SingularChartError",
    "SolverError",
    "UnknownContactModelError",
    "UnknownOptionError",
    "ViewerError",
]


class PingraspError(Exception):
    """Base class of every exception raised by pingrasp."""


class InvalidInputError(PingraspError, ValueError):
    """An argument has the right kind but a value that pingrasp cannot use."""


class InvalidTypeError(PingraspError, TypeError):
    """An argument is of the wrong kind (e.g. a list where a ``pin.SE3`` is expected).

    Attributes:
        name: name of the argument.
        expected: what was expected, in words.
        got: the type that was passed.
    """

    def __init__(self, name: str, expected: str, got: object) -> None:
        self.name = name
        self.expected = expected
        self.got = type(got)
        super().__init__(f"{name} must be {expected}, got an object of type {type(got).__name__}")


class ShapeError(InvalidInputError):
    """An array has the wrong shape.

    Attributes:
        name: name of the argument.
        expected: the expected shape, in words (e.g. ``"(3,)"`` or ``"(B, n, 3)"``).
        shape: the shape that was passed.
    """

    def __init__(self, name: str, expected: str, shape: tuple[int, ...]) -> None:
        self.name = name
        self.expected = expected
        self.shape = tuple(shape)
        super().__init__(f"{name} must have shape {expected}, got shape {self.shape}")


class NonFiniteError(InvalidInputError):
    """An array holds NaN or infinite entries.

    Attributes:
        name: name of the argument.
        indices: multi-indices of the first few non-finite entries.
    """

    def __init__(self, name: str, indices: Sequence[tuple[int, ...]]) -> None:
        self.name = name
        self.indices = [tuple(int(i) for i in idx) for idx in indices]
        shown = ", ".join(str(i) for i in self.indices[:5])
        super().__init__(
            f"{name} holds NaN or infinite values (at {shown}); pass finite numbers only"
        )


class InvalidNormalError(InvalidInputError):
    """A surface normal is zero, not of unit length, or otherwise unusable.

    Attributes:
        normal: the normal that was passed.
        norm: its Euclidean norm.
    """

    def __init__(self, message: str, normal: object = None, norm: float | None = None) -> None:
        self.normal = normal
        self.norm = norm
        super().__init__(message)


class InvalidFrictionError(InvalidInputError):
    """A friction coefficient is negative, not finite, or above 100 (``MAX_FRICTION``).

    Attributes:
        name: name of the coefficient (``mu`` or ``torsion_mu``).
        value: the value that was passed.
    """

    def __init__(self, name: str, value: object) -> None:
        self.name = name
        self.value = value
        super().__init__(
            f"{name} must be a finite friction coefficient from 0 to 100 [-], got {value!r} (measured "
            "coefficients stay below about 10; at 100 the cone is within 0.6 degrees of a "
            "half-space)"
        )


class UnknownContactModelError(InvalidInputError):
    """A contact model name that pingrasp does not know.

    Attributes:
        value: what was passed.
        valid: the valid names.
    """

    def __init__(self, value: object, valid: Sequence[str]) -> None:
        self.value = value
        self.valid = list(valid)
        super().__init__(
            f"unknown contact model {value!r}; valid models are: {', '.join(self.valid)}"
        )


class UnknownOptionError(InvalidInputError, TypeError):
    """A keyword argument that the function does not take (a misspelt option is never dropped).

    Attributes:
        function: the function's name.
        name: the keyword passed.
        valid: the keywords the function takes.
    """

    def __init__(self, function: str, name: str, valid: Iterable[str]) -> None:
        import difflib

        self.function = function
        self.name = name
        self.valid = sorted(valid)
        close = difflib.get_close_matches(name, self.valid, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        super().__init__(
            f"{function}() got an unknown keyword {name!r}{hint} (it takes: "
            f"{', '.join(self.valid)})"
        )


class InvalidPoseError(InvalidInputError):
    """A placement whose rotation is not a proper rotation matrix (orthonormal, det = +1).

    Attributes:
        name: name of the argument.
        orthogonality_error: :math:`\\|R^T R - I\\|_\\infty`.
        determinant: :math:`\\det R`.
    """

    def __init__(self, name: str, orthogonality_error: float, determinant: float) -> None:
        self.name = name
        self.orthogonality_error = float(orthogonality_error)
        self.determinant = float(determinant)
        super().__init__(
            f"{name}.rotation is not a rotation matrix (|R^T R - I| = {orthogonality_error:.3g}, "
            f"det R = {determinant:.6g}); build it with pin.Quaternion(...).normalized().matrix() "
            "or orthonormalize it"
        )


class EmptyGraspError(InvalidInputError):
    """A grasp with no contacts, where at least one is needed."""


class NotPlanarError(InvalidInputError):
    """A planar analysis was asked for contacts that do not lie in the object's x-y plane.

    Attributes:
        index: index of the first offending contact.
        point_z: out-of-plane coordinate of its point [m].
        normal_z: z component of its unit normal [-].
    """

    def __init__(self, index: int, point_z: float, normal_z: float, tol: float) -> None:
        self.index = int(index)
        self.point_z = float(point_z)
        self.normal_z = float(normal_z)
        super().__init__(
            f"contact {index} is not planar: point z = {point_z:.3g} m and normal z = "
            f"{normal_z:.3g} (both must be within {tol:g} of 0); a planar grasp has its contact "
            "points in the object's x-y plane and its normals in that plane"
        )


class GraspFileError(InvalidInputError):
    """A grasp file that cannot be used: missing, not a regular file, too large, not JSON, or not
    following the schema (``pingrasp/grasp_file.schema.json``).

    Attributes:
        path: the file.
        reason: what is wrong, and where in the file.
    """

    def __init__(self, path: str, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"{path}: {reason}")


class SolverError(PingraspError, RuntimeError):
    """A QP did not solve to the requested accuracy; its outcome says nothing about the grasp.

    Attributes:
        status: the solver's status name (e.g. ``"PROXQP_MAX_ITER_REACHED"``).
        problem: what was being solved (a short name such as ``"closure gauge LP"``).
        iterations: outer iterations run (the ones ``max_iter`` bounds).
        inner_iterations: inner (linear-system) iterations run, summed over the outer ones.
        primal_residual: the solver's primal residual at exit.
        dual_residual: the solver's dual residual at exit.
        data: the problem matrices (``H, g, A, b, C, l, u``), to reproduce the failure.
    """

    def __init__(
        self,
        problem: str,
        status: str,
        iterations: int,
        primal_residual: float,
        dual_residual: float,
        data: dict | None = None,
        inner_iterations: int | None = None,
    ) -> None:
        self.problem = problem
        self.status = status
        self.iterations = int(iterations)
        self.inner_iterations = None if inner_iterations is None else int(inner_iterations)
        #: the status of the fallback solver (HiGHS) when it was tried too, else None.
        self.fallback_status: str | None = None
        self.primal_residual = float(primal_residual)
        self.dual_residual = float(dual_residual)
        self.data = data or {}
        inner = "" if inner_iterations is None else f", {inner_iterations} inner"
        super().__init__(
            f"proxsuite did not solve the {problem}: status {status} after {iterations} "
            f"iterations{inner} (primal residual {primal_residual:.3g}, dual residual "
            f"{dual_residual:.3g}); loosen eps_abs or raise max_iter in SolverSettings, and "
            "report the problem data kept in this error's .data if it persists"
        )


class SimulationError(PingraspError, RuntimeError):
    """A contact simulation could not go on: its step diverged or its contact solver did not
    converge. Nothing about the grasp can be concluded from it (it is never reported as "held").

    Attributes:
        reason: what went wrong, and how to fix it.
        time: simulated time at the failing step [s].
        dt: the time step [s].
        residuals: the contact solver's residuals at exit (``primal``, ``dual``,
            ``complementarity``), empty when the solver was not the cause.
    """

    def __init__(
        self, reason: str, time: float, dt: float, residuals: dict[str, float] | None = None
    ) -> None:
        self.reason = reason
        self.time = float(time)
        self.dt = float(dt)
        self.residuals = dict(residuals or {})
        super().__init__(f"simulation stopped at t = {time:.4g} s (dt = {dt:.3g} s): {reason}")


class HullError(PingraspError, RuntimeError):
    """The convex hull of a grasp wrench space could not be computed (qhull failed).

    Attributes:
        reason: qhull's message.
    """

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(f"qhull could not build the grasp wrench space: {reason}")


class FrameNotFoundError(PingraspError, KeyError):
    """A frame (or link) name that the model does not have.

    Attributes:
        name: the name asked for.
        valid: the model's frame names.
    """

    def __init__(self, name: object, valid: Sequence[str]) -> None:
        self.name = name
        self.valid = list(valid)
        super().__init__(f"no frame named {name!r}; valid frames are: {', '.join(self.valid)}")

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class ModelError(PingraspError, ValueError):
    """A model (URDF or mesh) that cannot be loaded or used: unknown, missing or malformed."""


class PenetrationError(PingraspError, ValueError):
    """A finger link penetrates the object deeper than the contact tolerance.

    Attributes:
        finger: the finger.
        depth: penetration depth [m].
        tol: the tolerance [m].
        link: the penetrating link (None: the fingertip).
    """

    def __init__(self, finger: str, depth: float, tol: float, link: str | None = None) -> None:
        self.finger = finger
        self.depth = float(depth)
        self.tol = float(tol)
        self.link = link
        where = f"finger {finger}" + (f" ({link})" if link else "")
        super().__init__(
            f"{where} penetrates the object by {depth * 1e3:.3g} mm, more than the tolerance "
            f"{tol * 1e3:.3g} mm; open the finger, or pass on_penetration='report'"
        )


class DynamicsError(PingraspError, ValueError):
    """A constrained system that cannot be solved (e.g. redundant constraints: A M^-1 A^T singular)."""


class SingularChartError(PingraspError, ValueError):
    """The chart is singular at (u, v): :math:`c_u \\times c_v = 0` (e.g. a pole of the sphere).

    Attributes:
        u, v: the chart coordinates [rad or m].
    """

    def __init__(self, u: float, v: float, name: str) -> None:
        self.u, self.v = float(u), float(v)
        super().__init__(
            f"the {name} chart is singular at (u, v) = ({u:.6g}, {v:.6g}): c_u x c_v = 0, so there "
            "is no normal or Gauss frame there (for the sphere: cos u = 0, a pole); move off it"
        )


class NotOnSurfaceError(PingraspError, ValueError):
    """A point handed to an inverse chart is not on the surface.

    Attributes:
        point: the point; distance: its distance from the surface [m].
    """

    def __init__(self, point: np.ndarray, distance: float, name: str) -> None:
        self.point = np.asarray(point)
        self.distance = float(distance)
        super().__init__(
            f"the point {np.round(self.point, 9).tolist()} is {distance:.3g} m off the {name}; "
            "only points on the surface have chart coordinates"
        )


class ViewerError(PingraspError, RuntimeError):
    """The meshcat server could not be started or reached."""


class CommandError(PingraspError):
    """A user error of the ``pingrasp`` command line (a bad option value), reported in one line."""
