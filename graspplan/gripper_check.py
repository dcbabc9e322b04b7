"""``graspplan verify``'s re-check of a grasp's ``gripper`` record (docs/grippers.md).

Plain numpy, no collision library: everything the record states that follows from the two
contacts, the job's jaws and the object is recomputed or bounded independently.

* The frame: ``width = |p2 - p1|``, ``closing = (p2 - p1) / width``, the origin midway; the pose
  matrix is a proper rigid transform (orthonormal, determinant +1, last row ``0 0 0 1``) whose y
  and z columns are ``closing`` and ``approach``; the quaternion is a unit ``[x, y, z, w]`` with
  ``w >= 0`` whose rotation is the matrix's.
* The jaws: ``required_clearance`` and ``approaches`` are the job's; the collision boxes and pads
  are the ones the jaws put at that pose and width (names, extents, transforms).
* The verdict: ``collision_free`` exactly when the width fits the opening and the clearance
  reaches ``required_clearance``.
* The clearance against the object: every point of the object's surface is at least the true
  distance from each box, and the stated clearance (FCL's exact distance to the triangles, less the
  tessellation's deviation on a parametric surface) is at most the true distance. So for points
  sampled on the object (the mesh's vertices, or the surface's tessellation points) the stated
  clearance must not exceed any point's distance to any collision box, the two contacts' included
  (so a huge clearance fails even when the object cannot be rebuilt): a necessary condition that
  FCL does not enter (a forged or wrong clearance, a box through the object, is caught where a
  sampled point is closer). The exact distance itself is not recomputed: verify says so.
"""

from __future__ import annotations

import numpy as np

from .gripper.geometry import Jaws, box_transform, closing_frame, pose

#: relative agreement of recomputed frame quantities (lengths relative to the object's size)
RELATIVE = 1e-8
#: tessellation resolution of the points sampled on a parametric or CSG object (a mesh's own
#: vertices are used as they are)
GRIPPER_SAMPLING = 24


def _matrix(value, shape, key: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{key}: not a {shape} array of numbers") from None
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise ValueError(f"{key}: not a finite {shape} array")
    return array


def rotation_of_quaternion(q) -> np.ndarray:
    """The rotation matrix of a unit quaternion ``[x, y, z, w]`` (the closed form)."""
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def box_distances(points: np.ndarray, extents, transform) -> np.ndarray:
    """Euclidean distance of each point to the solid box (0 inside)."""
    local = (points - transform[:3, 3]) @ transform[:3, :3]
    outside = np.maximum(np.abs(local) - 0.5 * np.asarray(extents, dtype=float), 0.0)
    return np.linalg.norm(outside, axis=1)


def _boxes_agree(stated, expected, size: float, key: str) -> str:
    if not isinstance(stated, list) or len(stated) != len(expected):
        return f"{key}: {len(expected)} boxes expected from the jaws"
    for i, (entry, (name, extents, transform)) in enumerate(zip(stated, expected)):
        where = f"{key}[{i}]"
        if not isinstance(entry, dict) or entry.get("name") != name or not isinstance(entry.get("box"), dict):
            return f"{where}: expected the box {name!r}"
        try:
            got_extents = _matrix(entry["box"].get("extents"), (3,), f"{where}.box.extents")
            got_transform = _matrix(entry["box"].get("transform"), (4, 4), f"{where}.box.transform")
        except ValueError as error:
            return str(error)
        if not np.allclose(got_extents, extents, rtol=RELATIVE, atol=RELATIVE * size):
            return f"{where}.box.extents = {got_extents.tolist()} but the jaws give {np.asarray(extents).tolist()}"
        if not np.allclose(got_transform, transform, rtol=0.0, atol=RELATIVE * size):
            return f"{where}.box.transform is not where the jaws put {name} at this pose and width"
    return ""


def check_gripper(record, points: np.ndarray, jaws: Jaws, size: float, samples: np.ndarray | None = None) -> str:
    """``""`` when the record agrees with the contacts ``points`` (2, 3; object frame), the job's
    ``jaws`` and, given ``samples`` (N, 3 points on the object), the object; else the first
    disagreement. ``size`` scales the length tolerances."""
    with np.errstate(over="ignore", invalid="ignore"):  # huge numbers fail the checks, quietly
        return _check(record, points, jaws, size, samples)


def _check(record, points: np.ndarray, jaws: Jaws, size: float, samples) -> str:
    if not isinstance(record, dict):
        return "gripper: not a mapping"
    if len(points) != 2:
        return f"gripper: a parallel-jaw grasp has 2 contacts, not {len(points)}"
    try:
        origin, closing, width = closing_frame(points[0], points[1])
    except ValueError as error:
        return f"gripper: {error}"
    tolerance = RELATIVE * size
    try:
        matrix = _matrix(record.get("pose", {}).get("matrix") if isinstance(record.get("pose"), dict) else None,
                         (4, 4), "gripper.pose.matrix")
        position = _matrix(record["pose"].get("position"), (3,), "gripper.pose.position")
        quaternion = _matrix(record["pose"].get("quaternion_xyzw"), (4,), "gripper.pose.quaternion_xyzw")
        approach = _matrix(record.get("approach"), (3,), "gripper.approach")
        stated_closing = _matrix(record.get("closing"), (3,), "gripper.closing")
        stated_width = _matrix(record.get("width"), (), "gripper.width")
    except ValueError as error:
        return str(error)
    rotation = matrix[:3, :3]
    if not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0], rtol=0.0, atol=0.0):
        return "gripper.pose.matrix: the last row is not 0 0 0 1"
    if not (np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9) and np.linalg.det(rotation) > 0):
        return "gripper.pose.matrix: not a rotation (orthonormal, determinant +1)"
    if not (abs(np.linalg.norm(quaternion) - 1.0) <= 1e-9 and quaternion[3] >= 0.0):
        return "gripper.pose.quaternion_xyzw: not a unit quaternion with w >= 0"
    if not np.allclose(rotation_of_quaternion(quaternion), rotation, atol=1e-9):
        return "gripper.pose.quaternion_xyzw: its rotation is not the matrix's"
    if not (np.allclose(position, matrix[:3, 3], rtol=0.0, atol=tolerance)
            and np.allclose(position, origin, rtol=0.0, atol=tolerance)):
        return "gripper.pose.position: not midway between the two contacts (the matrix's translation)"
    if not abs(float(stated_width) - width) <= tolerance:
        return f"gripper.width = {float(stated_width)!r} but the contacts are {width!r} apart"
    if not (np.allclose(stated_closing, closing, atol=1e-9) and np.allclose(rotation[:, 1], closing, atol=1e-9)):
        return "gripper.closing: not the direction from contact 1 to contact 2 (the pose's y axis)"
    if not np.allclose(approach, rotation[:, 2], atol=1e-9):
        return "gripper.approach: not the pose's z axis"
    if record.get("approaches") != jaws.approaches:
        return f"gripper.approaches = {record.get('approaches')!r} but the job's jaws try {jaws.approaches}"
    free = record.get("free_approaches")
    if not (isinstance(free, int) and not isinstance(free, bool) and 0 <= free <= jaws.approaches):
        return f"gripper.free_approaches = {free!r}: not a count of the approaches"
    required = record.get("required_clearance")
    if not (isinstance(required, (int, float)) and abs(float(required) - jaws.clearance) <= RELATIVE * max(jaws.clearance, tolerance)):
        return f"gripper.required_clearance = {required!r} but the job's jaws need {jaws.clearance!r}"
    frame = pose(rotation, origin)
    for key, boxes in (("geometry", jaws.collision_boxes(width)), ("pads", jaws.pads(width))):
        expected = [(name, extents, box_transform(frame, centre)) for name, extents, centre in boxes]
        failure = _boxes_agree(record.get(key), expected, size, f"gripper.{key}")
        if failure:
            return failure
    clearance = record.get("clearance")
    if clearance is not None and not (isinstance(clearance, (int, float)) and not isinstance(clearance, bool)
                                      and np.isfinite(clearance)):
        return f"gripper.clearance = {clearance!r}: not a finite number or null"
    fits = bool(jaws.fits(width))
    expected_free = fits and clearance is not None and float(clearance) >= jaws.clearance
    if record.get("collision_free") is not expected_free:
        return (f"gripper.collision_free = {record.get('collision_free')!r} but the width "
                f"{'fits' if fits else 'does not fit'} and the clearance is {clearance!r} "
                f"(required {jaws.clearance!r})")
    if expected_free and free < 1:
        return "gripper.free_approaches: 0, yet the grasp is collision-free"
    if clearance is not None:
        # the contacts lie on the object too (verify checks that where it can rebuild the object)
        on_object = points if samples is None else np.vstack([samples, points])
        for name, extents, centre in jaws.collision_boxes(width):
            nearest = float(box_distances(on_object, extents, box_transform(frame, centre)).min())
            if not float(clearance) <= nearest + tolerance:
                return (f"gripper.clearance = {float(clearance)!r}, but a point of the object is {nearest!r} "
                        f"from the collision box {name}")
    return ""


class GripperCheck:
    """The job's jaws and points sampled on the object, built on first use, for the grasps'
    ``gripper`` records (:mod:`graspplan.gripper_check`)."""

    def __init__(self, job: dict, objects, size_of):
        self.job, self.objects, self.size_of = job, objects, size_of
        self.built = False
        self.jaws = self.samples = None
        self.reason = ""
        self.size = 1.0

    def _build(self) -> None:
        self.built = True
        from .errors import SpecError
        from .spec import parse_job

        try:
            spec = parse_job(self.job, "<result>")
        except SpecError as error:
            self.reason = f"the job cannot be read ({error.key}: {error.message})"
            return
        if spec.gripper is None:
            self.reason = "the job has no gripper: section"
            return
        self.jaws = Jaws.from_spec(spec.gripper.jaws)
        self.size = self.jaws.max_width  # the job's own scale (validated by the spec), not a number of the result
        if self.objects is not None and self.objects.surface is not None:
            surface = self.objects.surface
            self.size = self.size_of(surface)
            self.samples = surface.tessellate(GRIPPER_SAMPLING)[0]

    def failure(self, grasp: dict, skip) -> str:
        """The first disagreement of ``grasp``'s record (``""`` when none); ``skip(what)`` names
        what cannot be checked."""
        if not self.built:
            self._build()
        if self.jaws is None:
            skip(f"grasps[].gripper ({self.reason})")
            return ""
        if self.samples is None:
            skip("grasps[].gripper.clearance against the object (the object cannot be rebuilt)")
        skip("grasps[].gripper.clearance's exact value (FCL's distance; verify checks that no "
             "point of the object is nearer a collision box)")
        points = np.array([entry.get("point") for entry in grasp["contacts"]], dtype=float)  # checked by verify already
        return check_gripper(grasp["gripper"], points, self.jaws, self.size, self.samples)
