"""The contacts' trajectories on the object in 3-D views (paper Figs. 5-7, 9-11, 14-16, 19, 21).

The object is drawn opaque from ``surface.tessellate()``. Each finger's path (the iterates of the
reported grasps' starts, phase one included) is drawn in the finger's colour, solid where the
surface faces the viewer and dashed and faint where it runs behind the object; the ranked final
grasps are marked (rank 1 with discs, the others with squares, triangles, ...). Views are
orthographic, so "faces the viewer" is the sign of ``normal . eye``.
"""

from __future__ import annotations

import numpy as np

from ..vectors import cross
from .canvas import OBJECT_COLOUR, finger_colour, new_figure, shaded_colours
from .traces import FlowTraces

#: (elevation, azimuth) in degrees of the three views: two opposite sides, then the top view
VIEWS = ((25.0, -60.0), (25.0, 120.0), (90.0, -90.0))
RANK_MARKERS = ("o", "s", "^", "D", "v", "P")
#: icosphere subdivision level of the drawn object (5120 triangles for parametric surfaces)
RESOLUTION = 4


def eye_direction(elevation: float, azimuth: float) -> np.ndarray:
    """Unit vector from the scene towards the camera of matplotlib's (elev, azim) view."""
    e, a = np.radians(elevation), np.radians(azimuth)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def face_normals(vertices, faces, center) -> np.ndarray:
    """Unit outward normals of the (F, 3) triangles of a consistently wound closed surface.

    The faces' own winding gives the normals (right on non-convex parts too, such as a bore's
    wall), all turned over when most of them point towards ``center`` (a mesh wound inwards)."""
    triangles = vertices[faces]
    normals = cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    away = np.sum(normals * (triangles.mean(axis=1) - center), axis=1) >= 0
    return normals if away.mean() >= 0.5 else -normals


def object_tessellation(surface, resolution: int = RESOLUTION):
    """The triangles the pictures draw the object with: ``surface.tessellate(resolution)``, except
    for a superquadric, drawn from a grid on each face of a box of its radii projected onto it
    (about as many triangles), so its rounded edges run along rows of vertices instead of the
    zigzag an icosphere's projection gives them (the staircase in the shading)."""
    surface = getattr(surface, "base", surface)  # a fixture's surface draws its object's
    if getattr(surface, "kind", "") != "superquadric" or not hasattr(surface, "radii"):
        return surface.tessellate(resolution)
    n = max(2, int(round(np.sqrt(20 * 4**resolution / 12))))
    u = np.linspace(-1.0, 1.0, n + 1)
    a, b = np.meshgrid(u, u, indexing="ij")
    a, b = a.ravel(), b.ravel()
    one = np.ones_like(a)
    index = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    cells = np.stack([index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[1:, 1:].ravel(), index[:-1, 1:].ravel()], axis=1)
    grid_faces = np.concatenate([cells[:, [0, 1, 2]], cells[:, [0, 2, 3]]])
    points, faces = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            others = [i for i in range(3) if i != axis]
            face = np.zeros((len(a), 3))
            face[:, axis] = sign * one
            face[:, others[0]], face[:, others[1]] = a, b
            faces.append(grid_faces + sum(len(p) for p in points))
            points.append(face)
    import trimesh

    # trimesh merges the vertices the six grids share; fix_normals winds every triangle outward
    mesh = trimesh.Trimesh(np.concatenate(points) * np.asarray(surface.radii), np.concatenate(faces))
    mesh.fix_normals()
    vertices = surface.project(np.asarray(mesh.vertices)).points
    return vertices, np.asarray(mesh.faces)


def smooth_normals(vertices, faces, normals) -> np.ndarray:
    """Per-triangle shading normals from the vertex normals (the area-weighted mean of the
    triangles around each vertex), averaged over each triangle's corners: neighbouring triangles
    get nearly the same shade, so a faceted rounded body shades smoothly (no staircase)."""
    triangles = vertices[faces]
    weighted = normals * np.linalg.norm(cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]), axis=1)[:, None]
    at_vertices = np.zeros((len(vertices), 3))
    for corner in range(3):
        np.add.at(at_vertices, faces[:, corner], weighted)
    at_vertices /= np.maximum(np.linalg.norm(at_vertices, axis=1, keepdims=True), 1e-300)
    shading = at_vertices[faces].sum(axis=1)
    return shading / np.maximum(np.linalg.norm(shading, axis=1, keepdims=True), 1e-300)


def view_title(elevation: float, azimuth: float) -> str:
    """Where a view looks from, in words and degrees: ``"from +x -y, above (elevation 25°, azimuth -60°)"``."""
    if elevation >= 85.0:
        return f"top view, from +z (elevation {elevation:g}°, azimuth {azimuth:g}°)"
    if elevation <= -85.0:
        return f"bottom view, from -z (elevation {elevation:g}°, azimuth {azimuth:g}°)"
    eye = eye_direction(elevation, azimuth)
    sides = [(abs(eye[i]), ("+" if eye[i] > 0 else "-") + "xy"[i]) for i in range(2) if abs(eye[i]) > 0.3]
    words = " ".join(name for _, name in sorted(sides, reverse=True))
    if elevation >= 60.0:
        vertical = "high above"
    elif elevation > 10.0:
        vertical = "above"
    elif elevation < -10.0:
        vertical = "below"
    else:
        vertical = "level"
    return f"from {words}, {vertical} (elevation {elevation:g}°, azimuth {azimuth:g}°)"


def axis_labels(unit: str = "") -> tuple[str, str, str]:
    """``x (unit)``, ... (``object units`` when the result states none)."""
    unit = unit or "object units"
    return tuple(f"{name} ({unit})" for name in "xyz")


def light_for(eye) -> np.ndarray:
    """A light above and beside the camera."""
    light = np.asarray(eye, dtype=float) + np.array([0.0, 0.0, 0.7])
    return light / np.linalg.norm(light)


def set_equal_box(axes, lower, upper, zoom: float = 1.45, unit: str | None = None) -> None:
    """Equal scale on the three axes around the box [lower, upper]. With ``unit`` (a string, ""
    for unstated) the axes are drawn with a few ticks and labelled with the unit (a scale for
    the reader); without, they are hidden."""
    from matplotlib.ticker import MaxNLocator

    center = (lower + upper) / 2.0
    half = float(np.max(upper - lower)) / 2.0 * 1.05
    axes.set_xlim(center[0] - half, center[0] + half)
    axes.set_ylim(center[1] - half, center[1] + half)
    axes.set_zlim(center[2] - half, center[2] + half)
    axes.set_box_aspect((1.0, 1.0, 1.0), zoom=zoom)
    if unit is None:
        axes.set_axis_off()
        return
    end_on = abs(axes.elev) >= 85.0  # a top or bottom view: the z axis points at the viewer
    for axis, label in zip((axes.xaxis, axes.yaxis, axes.zaxis), axis_labels(unit)):
        axis.set_major_locator(MaxNLocator(4))
        axis.set_pane_color((1.0, 1.0, 1.0, 0.0))
        axis.label.set_size(7)
        axis.set_label_text(label)
        axis.labelpad = -4
    if end_on:
        axes.set_zticks([])
        axes.zaxis.set_label_text("")
    axes.tick_params(labelsize=6, pad=-2)


def draw_object(axes, vertices, faces, center, eye, colour=OBJECT_COLOUR) -> None:
    """The closed surface, opaque: faces turned away from the viewer are culled (they are hidden
    on a closed surface), and edges drawn in the face colour close the antialiasing seams
    through which the far side would otherwise show."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    triangles = vertices[faces]
    normals = face_normals(vertices, faces, center)
    front = normals @ eye > 0
    colours = shaded_colours(smooth_normals(vertices, faces, normals)[front], colour, light_for(eye))
    collection = Poly3DCollection(triangles[front], facecolors=colours, edgecolors=colours, linewidths=0.5)
    collection.set_zorder(1)
    axes.add_collection3d(collection)


def _path_segments(points, visible):
    """Split a (n, 3) path into runs of equal visibility: [(segment points, visible)]."""
    runs, begin = [], 0
    for i in range(1, len(points) + 1):
        if i == len(points) or visible[i] != visible[begin]:
            end = min(i + 1, len(points))  # overlap one point so runs join
            runs.append((points[begin:end], bool(visible[begin])))
            begin = i
    return runs


def _faces_viewer(surface, points, eye) -> np.ndarray:
    normals = surface.project(points).normals
    return normals @ eye > -1e-9


def _full_path(trace) -> np.ndarray | None:
    parts = []
    for phase in trace.phases:
        if phase.points is not None:
            parts.append(phase.points)
    return np.concatenate(parts) if parts else None


def trajectory_figure(data: FlowTraces, width: int = 1200, height: int = 480, views=VIEWS):
    """The reported grasps' contact paths and final contacts on the object, one panel per view."""
    vertices, faces = object_tessellation(data.surface, RESOLUTION)
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces)
    center = np.asarray(data.surface.center_of_mass, dtype=float)
    paths = [(t, _full_path(t)) for t in data.ranked_traces()]
    paths = [(t, p) for t, p in paths if p is not None]
    figure = new_figure(width, height)
    for column, (elevation, azimuth) in enumerate(views, start=1):
        axes = figure.add_subplot(1, len(views), column, projection="3d", computed_zorder=False)
        axes.set_proj_type("ortho")
        axes.view_init(elev=elevation, azim=azimuth)
        eye = eye_direction(elevation, azimuth)
        draw_object(axes, vertices, faces, center, eye)
        for trace, path in sorted(paths, key=lambda item: -item[0].rank):
            width_line = 2.0 if trace.rank == 1 else 1.1
            for finger in range(path.shape[1]):
                finger_path = path[:, finger]
                visible = _faces_viewer(data.surface, finger_path, eye)
                for segment, shown in _path_segments(finger_path, visible):
                    axes.plot(
                        segment[:, 0], segment[:, 1], segment[:, 2], color=finger_colour(finger),
                        linewidth=width_line if shown else 0.8, linestyle="-" if shown else "--",
                        alpha=1.0 if shown else 0.35, zorder=3 if shown else 2,
                    )
                start = finger_path[0]
                axes.scatter(
                    [start[0]], [start[1]], [start[2]], s=22, facecolors="white", edgecolors=[finger_colour(finger)],
                    linewidths=1.2, alpha=1.0 if visible[0] else 0.35, zorder=4, depthshade=False,
                )
        for grasp in sorted(data.grasps, key=lambda g: -g.rank):
            marker = RANK_MARKERS[(grasp.rank - 1) % len(RANK_MARKERS)]
            visible = grasp.normals @ eye > -1e-9
            for finger, point in enumerate(grasp.points):
                axes.scatter(
                    [point[0]], [point[1]], [point[2]], s=60 if grasp.rank == 1 else 30, marker=marker,
                    color=[finger_colour(finger)], edgecolors="black", linewidths=0.6,
                    alpha=1.0 if visible[finger] else 0.3, zorder=5, depthshade=False,
                )
        set_equal_box(axes, vertices.min(axis=0), vertices.max(axis=0), zoom=1.0, unit=data.length_unit)
        axes.set_title(view_title(elevation, azimuth), fontsize=8)
    _legend(figure, data, bool(paths))
    what = "contact trajectories" if paths else "contacts"
    figure.suptitle(f"{data.name}: {what} ({data.quality})", fontsize=11)
    figure.subplots_adjust(left=0.02, right=0.98, bottom=0.16, top=0.9, wspace=0.08)
    return figure


def _legend(figure, data: FlowTraces, with_paths: bool) -> None:
    from matplotlib.lines import Line2D

    fingers = max([data.finger_count] + [len(g.points) for g in data.grasps])
    roles = data.roles if len(data.roles) == fingers else ("finger",) * fingers
    handles = [Line2D([], [], color=finger_colour(i), linewidth=2.0, label=f"{roles[i]} {i + 1}") for i in range(fingers)]
    word = "rank" if with_paths else "grasp"
    if with_paths:
        handles.append(Line2D([], [], linestyle="none", marker="o", markerfacecolor="white", markeredgecolor="0.2", label="start"))
        handles.append(Line2D([], [], color="0.4", linestyle="--", alpha=0.5, label="behind the object"))
    for grasp in sorted(data.grasps, key=lambda g: g.rank)[: len(RANK_MARKERS)]:
        marker = RANK_MARKERS[(grasp.rank - 1) % len(RANK_MARKERS)]
        handles.append(
            Line2D([], [], linestyle="none", marker=marker, markerfacecolor="0.6", markeredgecolor="black", label=f"{word} {grasp.rank}")
        )
    figure.legend(handles=handles, loc="lower center", ncol=min(len(handles), 8), fontsize=8, frameon=False)
