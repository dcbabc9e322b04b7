"""A contact-point servoing run (``graspplan.servo/1``, ``graspplan servo``) as a report page.

The page shows the run's facts (the final g3, the time simulated, the largest contact residuals,
the loop that ran), a 3-D view of the object with the final contacts and each contact's path over
the object (``series.contacts[i].point``, the object's frame), and the series against time: g3
(log axis when it stays positive and spans three decades), the fingers' distance (two fingers) or
the contact triangle's perimeter (three) with the paper's optimum on a sphere (2R, 3 sqrt(3) R),
and the contact residuals. Every number read from the file is checked (finite, the shapes the
series promise) before anything is drawn: a bad one is a SpecError naming its key.
"""

from __future__ import annotations

import html
import math
from pathlib import Path

import numpy as np

from ..errors import SpecError
from .report_html import figure_html, length_unit, number_text
from .report_html import page as html_page
from .traces import surface_of_result

SERVO_SCHEMA = "graspplan.servo/1"
#: a positive series spanning more than this ratio is drawn on a log axis
LOG_RATIO = 1e3


def _array(value, file: str, key: str, shape_tail: tuple, length: int | None = None) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise SpecError(file, key, "not an array of numbers") from None
    if array.ndim != 1 + len(shape_tail) or array.shape[1:] != shape_tail or len(array) == 0:
        raise SpecError(file, key, f"not a non-empty array of shape (n{''.join(f', {d}' for d in shape_tail)})")
    if length is not None and len(array) != length:
        raise SpecError(file, key, f"{len(array)} entries where series.t has {length}")
    if not np.all(np.isfinite(array)):
        raise SpecError(file, key, "holds a NaN or an infinity")
    return array


def servo_series(document: dict, file: str = "<servo result>") -> dict:
    """The checked series of a servo document: ``t``, ``g3``, ``paths`` (n, k, 3), ``shape`` (the
    distance or perimeter, or None) with its name, and the ``residuals`` by name."""
    if not isinstance(document, dict) or document.get("schema") != SERVO_SCHEMA:
        raise SpecError(file, "schema", f"not a graspplan servo result (expected {SERVO_SCHEMA!r})")
    series = document.get("series")
    if not isinstance(series, dict):
        raise SpecError(file, "series", "missing (a mapping of recorded series)")
    t = _array(series.get("t"), file, "series.t", ())
    n = len(t)
    g3 = _array(series.get("g3"), file, "series.g3", (), n)
    contacts = series.get("contacts")
    if not isinstance(contacts, list) or not contacts:
        raise SpecError(file, "series.contacts", "not a non-empty list of contacts")
    paths = []
    for i, contact in enumerate(contacts):
        if not isinstance(contact, dict):
            raise SpecError(file, f"series.contacts[{i}]", "not a mapping")
        paths.append(_array(contact.get("point"), file, f"series.contacts[{i}].point", (3,), n))
    shape_name = next((name for name in ("distance", "perimeter") if name in series), None)
    shape = None if shape_name is None else _array(series[shape_name], file, f"series.{shape_name}", (), n)
    residuals = series.get("residuals") if isinstance(series.get("residuals"), dict) else {}
    checked = {name: _array(values, file, f"series.residuals.{name}", (), n) for name, values in residuals.items()}
    return {"t": t, "g3": g3, "paths": np.stack(paths, axis=1), "shape": shape, "shape_name": shape_name,
            "residuals": checked}


def _log(values: np.ndarray) -> bool:
    return bool(np.all(values > 0) and values.max() / values.min() > LOG_RATIO)


def series_figure(data: dict, optimum: float | None, unit: str):
    """g3, the distance or perimeter, and the residuals against time (plotly subplots)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    shape_name = data["shape_name"]
    titles = ["g3 (simplified analytic centre)"] + ([shape_name] if shape_name else []) + ["contact residuals"]
    figure = make_subplots(rows=1, cols=len(titles), subplot_titles=titles)
    t = data["t"]
    figure.add_trace(go.Scatter(x=t, y=data["g3"], mode="lines", name="g3", line={"width": 2}), row=1, col=1)
    if _log(data["g3"]):
        figure.update_yaxes(type="log", row=1, col=1)
    column = 1
    length = f" ({unit})" if unit else ""
    if shape_name:
        column = 2
        figure.add_trace(go.Scatter(x=t, y=data["shape"], mode="lines", name=shape_name, line={"width": 2}), row=1, col=2)
        if optimum is not None:
            figure.add_trace(go.Scatter(x=[t[0], t[-1]], y=[optimum, optimum], mode="lines", name=f"optimum {optimum:.6g}",
                                        line={"dash": "dash", "color": "rgb(120, 120, 120)"}), row=1, col=2)
        figure.update_yaxes(title_text=shape_name + length, row=1, col=2)
    column += 1
    residuals = data["residuals"]
    for name, values in residuals.items():
        figure.add_trace(go.Scatter(x=t, y=values, mode="lines", name=f"residual: {name}"), row=1, col=column)
    if residuals and all(_log(v) for v in residuals.values()):
        figure.update_yaxes(type="log", row=1, col=column)
    for col in range(1, column + 1):
        figure.update_xaxes(title_text="time (s)", row=1, col=col, gridcolor="rgb(230, 230, 230)")
    figure.update_yaxes(gridcolor="rgb(230, 230, 230)", exponentformat="power")
    figure.update_layout(height=400, margin={"l": 60, "r": 20, "t": 40, "b": 50}, paper_bgcolor="white", plot_bgcolor="white")
    return figure


def servo_page(document: dict, file: str = "<servo result>", base_dir: Path | None = None, back: str | None = None) -> str:
    """The HTML page of one servo document (``graspplan.servo/1``)."""
    from .report_figures import grasp_figure

    data = servo_series(document, file)
    job, surface, _ = surface_of_result(document, file, base_dir)
    final = document.get("final") if isinstance(document.get("final"), dict) else {}
    contacts = final.get("contacts")
    if not isinstance(contacts, list) or len(contacts) != data["paths"].shape[1]:
        raise SpecError(file, "final.contacts", f"not a list of {data['paths'].shape[1]} contacts (one per series)")
    for i, contact in enumerate(contacts):
        for key in ("point", "normal"):
            value = contact.get(key) if isinstance(contact, dict) else None
            _array([value], file, f"final.contacts[{i}].{key}", (3,))
    unit = length_unit(document)
    optimum = None
    if job.object.kind == "sphere" and data["shape_name"]:
        radius = float(job.object.sphere.radius)
        optimum = 2.0 * radius if data["shape_name"] == "distance" else 3.0 * math.sqrt(3.0) * radius
    name = job.name or Path(file).stem
    residuals = final.get("max_residuals") if isinstance(final.get("max_residuals"), dict) else {}
    facts = [f"servo result <code>{html.escape(Path(file).name)}</code>",
             f"final g3 <b>{number_text(float(data['g3'][-1]))}</b>",
             f"simulated {number_text(float(data['t'][-1]))} s ({len(data['t'])} recorded steps)",
             f"object: {html.escape(job.object.kind)}",
             f"loop: {html.escape(str(final.get('engine', 'n/a')))}"]
    facts += [f"largest {html.escape(str(k))} residual {number_text(v)}" for k, v in residuals.items()]
    parts = []
    if back:
        parts.append(f'<p><a href="{html.escape(back)}">&larr; batch summary</a></p>')
    parts.append(f"<h1>{html.escape(name)}</h1>")
    parts.append("<p>" + " &middot; ".join(facts) + "</p>")
    parts.append("<p class='muted'>Contact-point servoing (paper Section VII, docs/servo.md): the object moves with the "
                 "commanded twist while the fingers roll the contacts towards the grasp that minimises g3. The 3-D view "
                 "shows each contact's path over the object (object frame) and the final contacts.</p>")
    figure = grasp_figure(surface, {"contacts": contacts}, data["paths"],
                          job.contacts.model if job.contacts is not None else None,
                          job.contacts.mu if job.contacts is not None else None, unit)
    parts.append("<h2>The contacts' paths</h2>")
    parts.append(figure_html(figure, "servo-view"))
    parts.append("<h2>Against time</h2>")
    if optimum is not None:
        parts.append(f"<p class='muted'>Dashed: the optimum on the sphere, {number_text(optimum)} "
                     f"({'2R' if data['shape_name'] == 'distance' else '3 sqrt(3) R'}).</p>")
    parts.append(figure_html(series_figure(data, optimum, unit), "servo-series"))
    return html_page(f"graspplan: {name}", "\n".join(parts), plotly_js=True)
