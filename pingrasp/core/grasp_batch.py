"""Many grasps for the batch functions, of any contact counts, grouped by count once.

The compiled batch kernels take grasps of one contact count as arrays (B, n, 3). A
:class:`GraspBatch` holds grasps of any counts (the contact sets a planner or a grasp file gives),
stacked, with one friction coefficient and one id per grasp; its :attr:`~GraspBatch.groups` split
it by count once, and :func:`~pingrasp.score_grasps`, :func:`~pingrasp.batch_optimal_contact_forces`,
:func:`~pingrasp.robust_quality` and :func:`~pingrasp.closure_tolerances` take it in place of their
``points, inward_normals``, returning one entry per grasp in the batch's order::

    batch = pg.GraspBatch.from_contact_sets([grasp_a.contacts, grasp_b.contacts])
    scores = pg.score_grasps(batch)                  # scores.epsilon[1] is grasp_b's
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

from .._validation import (
    MAX_FRICTION,
    as_array,
    as_float_array,
    as_unit_vectors,
    check_friction,
    check_points,
)
from ..errors import (
    EmptyGraspError,
    InvalidFrictionError,
    InvalidInputError,
    InvalidTypeError,
    ShapeError,
)
from .contact import Contact, ContactModel

__all__ = ["GraspBatch", "GraspGroup", "refuse_given_twice", "split_per_grasp"]

#: The most grasps one batch holds (its arrays are built whole).
MAX_GRASPS = 100_000_000


@dataclass(frozen=True, eq=False)
class GraspGroup:
    """The grasps of a batch that have one contact count (a view for the batch kernels).

    Attributes:
        index: their positions in the batch (k,).
        points: contact points (k, n, 3) [m].
        inward_normals: unit inward normals (k, n, 3) [-].
        x_axes: the contact frames' x axes (k, n, 3), or None.
        mu: friction coefficients (k,) [-].
    """

    index: np.ndarray
    points: np.ndarray
    inward_normals: np.ndarray
    x_axes: np.ndarray | None
    mu: np.ndarray

    @property
    def one_mu(self) -> float | np.ndarray:
        """``mu`` as one number when every grasp of the group has the same, else the array."""
        return float(self.mu[0]) if (self.mu == self.mu[0]).all() else self.mu


@dataclass(frozen=True, eq=False)
class GraspBatch:
    """Grasps of any contact counts, in one contact model, stacked contact after contact.

    Grasp b's contacts are rows ``offsets[b]:offsets[b + 1]`` of the stacked arrays. Build one
    with :meth:`from_arrays` or :meth:`from_contact_sets`; the constructor checks everything.

    Attributes:
        points: contact points in the object frame, all grasps stacked (N, 3) [m].
        inward_normals: unit inward normals (N, 3) [-] (to 1e-6, as given).
        x_axes: the contact frames' x axes (N, 3) (they orient the pyramids' edges), or None for
            :func:`~pingrasp.tangent_basis`'s.
        offsets: where each grasp starts, and N at the end (B + 1,).
        mu: Coulomb friction coefficient of each grasp (B,) [-].
        contact_model: the contact model of every contact.
        torsion_mu: torsional friction coefficient of every contact (soft fingers) [m].
        ids: one label per grasp (B,) (positions by default).
    """

    points: np.ndarray
    inward_normals: np.ndarray
    x_axes: np.ndarray | None
    offsets: np.ndarray
    mu: np.ndarray
    contact_model: ContactModel = ContactModel.POINT_FRICTION
    torsion_mu: float = 0.0
    ids: tuple[object, ...] = ()

    def __post_init__(self) -> None:
        points = check_points(self.points, (None, 3), "points")
        normals = as_array(self.inward_normals, points.shape, "inward_normals")
        as_unit_vectors(normals, "inward_normals")  # checked; kept as given (the batch
        # functions normalise them, so a batch scores bit for bit as its arrays)
        x_axes = None if self.x_axes is None else as_array(self.x_axes, points.shape, "x_axes")
        offsets = np.asarray(self.offsets)
        if offsets.ndim != 1 or len(offsets) < 1 or offsets.dtype.kind not in "iu":
            raise ShapeError("offsets", "(B + 1,) integers", offsets.shape)
        offsets = offsets.astype(np.int64)
        num = len(offsets) - 1
        if num > MAX_GRASPS:
            raise InvalidInputError(
                f"a GraspBatch holds at most {MAX_GRASPS:,} grasps, got {num:,}"
            )
        counts = np.diff(offsets)
        if offsets[0] != 0 or offsets[-1] != len(points) or (counts < 0).any():
            raise InvalidInputError(
                f"offsets must rise from 0 to the number of contacts ({len(points)}), "
                f"got {offsets[:3].tolist()}...{offsets[-1:].tolist()}"
            )
        if (counts == 0).any():
            raise EmptyGraspError(
                f"grasp {int(np.argmax(counts == 0))} of the batch has no contacts"
            )
        mu = _frictions(self.mu, num)
        ids = tuple(range(num)) if not self.ids else tuple(self.ids)
        if len(ids) != num:
            raise ShapeError("ids", f"({num},) (one per grasp)", (len(ids),))
        for name, value in (
            ("points", points),
            ("inward_normals", normals),
            ("x_axes", x_axes),
            ("offsets", offsets),
            ("mu", mu),
            ("contact_model", ContactModel.parse(self.contact_model)),
            ("torsion_mu", check_friction(self.torsion_mu, "torsion_mu")),
            ("ids", ids),
        ):
            if isinstance(value, np.ndarray):
                given = getattr(self, name)
                if isinstance(given, np.ndarray) and np.may_share_memory(value, given):
                    value = value.copy()  # frozen, and the caller's array stays writable
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def from_arrays(
        cls,
        points: npt.ArrayLike | Sequence[npt.ArrayLike],
        inward_normals: npt.ArrayLike | Sequence[npt.ArrayLike],
        *,
        mu: float | npt.ArrayLike,
        contact_model: ContactModel | str = ContactModel.POINT_FRICTION,
        torsion_mu: float = 0.0,
        x_axes: npt.ArrayLike | Sequence[npt.ArrayLike] | None = None,
        ids: Sequence[object] | None = None,
    ) -> GraspBatch:
        """A batch from arrays (B, n, 3), or from one array (n_b, 3) per grasp.

        Args:
            points: contact points [m]: (B, n, 3), or a sequence of (n_b, 3).
            inward_normals: unit inward normals, likewise [-].
            mu: one friction coefficient, or one per grasp (B,) [-].
            contact_model, torsion_mu: the contact model and torsional friction [m] of every contact.
            x_axes: the contact frames' x axes, likewise, or None.
            ids: one label per grasp, or None for positions.
        """
        stacked, counts = _stacked(points, "points")
        normals, other = _stacked(inward_normals, "inward_normals")
        if not np.array_equal(counts, other):
            raise ShapeError("inward_normals", "the shape of points", normals.shape)
        axes = None
        if x_axes is not None:
            axes, other = _stacked(x_axes, "x_axes")
            if not np.array_equal(counts, other):
                raise ShapeError("x_axes", "the shape of points", axes.shape)
        num = len(counts)
        return cls(
            points=stacked,
            inward_normals=normals,
            x_axes=axes,
            offsets=np.concatenate([[0], np.cumsum(counts, dtype=np.int64)]),
            mu=np.full(num, check_friction(mu, "mu")) if np.ndim(mu) == 0 else _frictions(mu, num),
            contact_model=ContactModel.parse(contact_model),
            torsion_mu=torsion_mu,
            ids=() if ids is None else tuple(ids),
        )

    @classmethod
    def from_contact_sets(
        cls, contact_sets: Sequence[Sequence[Contact]], *, ids: Sequence[object] | None = None
    ) -> GraspBatch:
        """A batch of grasps given as :class:`~pingrasp.Contact` sets (each a grasp's contacts).

        The contacts' frames give the points, normals and x axes, so each grasp scores as the
        one-grasp functions score its contacts. Every contact must have the batch's one model and
        torsional friction, and the contacts of a grasp one mu (the kernels take one per grasp).
        """
        if isinstance(contact_sets, (str, bytes)) or not isinstance(contact_sets, Sequence):
            raise InvalidTypeError(
                "contact_sets", "a sequence of contact sequences (one per grasp)", contact_sets
            )
        models: set[ContactModel] = set()
        torsions: set[float] = set()
        points: list[np.ndarray] = []
        normals: list[np.ndarray] = []
        axes: list[np.ndarray] = []
        mus: list[float] = []
        for b, contacts in enumerate(contact_sets):
            if not isinstance(contacts, Sequence) or not all(
                isinstance(c, Contact) for c in contacts
            ):
                raise InvalidTypeError(
                    f"contact_sets[{b}]", "a sequence of pingrasp.Contact", contacts
                )
            if not contacts:
                raise EmptyGraspError(f"contact_sets[{b}] has no contacts")
            grasp_mu = {c.mu for c in contacts}
            if len(grasp_mu) > 1:
                raise InvalidInputError(
                    f"the contacts of contact_sets[{b}] have different mu ({sorted(grasp_mu)}); "
                    "the batch takes one mu per grasp"
                )
            models.update(c.contact_model for c in contacts)
            torsions.update(c.torsion_mu for c in contacts)
            rotations = np.array([c.oMc.rotation for c in contacts])
            points.append(np.array([c.oMc.translation for c in contacts]))
            normals.append(rotations[:, :, 2])
            axes.append(rotations[:, :, 0])
            mus.append(contacts[0].mu)
        if len(models) > 1 or len(torsions) > 1:
            raise InvalidInputError(
                "a GraspBatch has one contact model and one torsion_mu; got models "
                f"{sorted(m.value for m in models)} and torsion_mu {sorted(torsions)}"
            )
        return cls.from_arrays(
            points,
            normals,
            mu=np.array(mus),
            contact_model=models.pop() if models else ContactModel.POINT_FRICTION,
            torsion_mu=torsions.pop() if torsions else 0.0,
            x_axes=axes,
            ids=ids,
        )

    def __len__(self) -> int:
        return len(self.offsets) - 1

    @property
    def counts(self) -> np.ndarray:
        """The number of contacts of each grasp (B,)."""
        return np.diff(self.offsets)

    @cached_property
    def groups(self) -> tuple[GraspGroup, ...]:
        """The grasps split by contact count, in increasing count (computed once)."""
        counts = self.counts
        out = []
        for n in np.unique(counts).tolist():
            index = np.flatnonzero(counts == n)
            rows = (self.offsets[index][:, None] + np.arange(n)).ravel()
            out.append(
                GraspGroup(
                    index=index,
                    points=self.points[rows].reshape(-1, n, 3),
                    inward_normals=self.inward_normals[rows].reshape(-1, n, 3),
                    x_axes=None if self.x_axes is None else self.x_axes[rows].reshape(-1, n, 3),
                    mu=self.mu[index],
                )
            )
        return tuple(out)

    @cached_property
    def groups_by_mu(self) -> tuple[GraspGroup, ...]:
        """The groups split further by friction coefficient: one count and one mu in each, for
        the functions that take one mu."""
        out = []
        for group in self.groups:
            for value in np.unique(group.mu).tolist():
                keep = group.mu == value
                out.append(
                    GraspGroup(
                        index=group.index[keep],
                        points=group.points[keep],
                        inward_normals=group.inward_normals[keep],
                        x_axes=None if group.x_axes is None else group.x_axes[keep],
                        mu=group.mu[keep],
                    )
                )
        return tuple(out)

    def contacts(self, b: int) -> list[Contact]:
        """Grasp b's contacts, for the one-grasp functions."""
        b = range(len(self))[b]
        rows = range(int(self.offsets[b]), int(self.offsets[b + 1]))
        return [
            Contact.from_point_normal(
                self.points[i],
                self.inward_normals[i],
                self.contact_model,
                float(self.mu[b]),
                self.torsion_mu,
                x_axis=None if self.x_axes is None else self.x_axes[i],
            )
            for i in rows
        ]


def _stacked(value: object, name: str) -> tuple[np.ndarray, np.ndarray]:
    """All grasps' rows stacked (N, 3) and each grasp's count (B,), from an array (B, n, 3) or a
    sequence of arrays (n_b, 3)."""
    if (
        isinstance(value, np.ndarray)
        or not isinstance(value, Sequence)
        or (len(value) and np.ndim(value[0]) == 3)
    ):
        array = as_array(value, (None, None, 3), name)
        return array.reshape(-1, 3), np.full(array.shape[0], array.shape[1], dtype=np.int64)
    try:  # nested lists of equal lengths: one array
        whole: np.ndarray | None = np.asarray(value, dtype=np.float64)
    except (ValueError, TypeError):
        whole = None
    if whole is not None and whole.ndim == 3:
        array = as_array(value, (None, None, 3), name)
        return array.reshape(-1, 3), np.full(array.shape[0], array.shape[1], dtype=np.int64)
    arrays = [as_array(v, (None, 3), f"{name}[{b}]") for b, v in enumerate(value)]
    counts = np.array([len(a) for a in arrays], dtype=np.int64)
    return (np.concatenate(arrays) if arrays else np.zeros((0, 3))), counts


def _frictions(value: object, num: int) -> np.ndarray:
    """One friction coefficient per grasp (num,), each checked as :func:`check_friction` does."""
    try:
        array = as_float_array(value, "mu")
    except InvalidTypeError as exc:
        raise InvalidFrictionError("mu", value) from exc
    if array.shape != (num,):
        raise ShapeError("mu", f"({num},) (one per grasp)", array.shape)
    bad = ~(np.isfinite(array) & (array >= 0.0) & (array <= MAX_FRICTION))
    if bad.any():
        b = int(np.argmax(bad))
        check_friction(float(array[b]), f"mu[{b}]")
    return array


def refuse_given_twice(function: str, **given: object) -> None:
    """A GraspBatch brings its own normals, friction, contact model, torsion and x axes: giving
    them too (keywords not None) is an error, not a choice between two."""
    twice = [name for name, value in given.items() if value is not None]
    if twice:
        raise InvalidInputError(
            f"{function} got a GraspBatch and {', '.join(twice)}: the batch holds "
            f"{'them' if len(twice) > 1 else 'it'} (build the batch with the values wanted)"
        )


def split_per_grasp(value: object, batch: GraspBatch, name: str) -> Callable[[np.ndarray], Any]:
    """A per-grasp array (B,) split by a group's index; anything else passed on as it is."""
    if isinstance(value, str) or np.ndim(value) == 0:  # type: ignore[arg-type]
        return lambda index: value
    array = as_float_array(value, name)
    if array.shape != (len(batch),):
        raise ShapeError(name, f"a number or ({len(batch)},) (one per grasp)", array.shape)
    return lambda index: array[index]
