"""A result, or a batch of them, as self-contained HTML pages that work offline (``graspplan report``).

One page per result: the job, the ranked grasps with their quality, force closure and certificate
(re-checked here by :func:`graspplan.verify.verify_result`, grasp by grasp), every metric, an
interactive 3-D view of each grasp (:func:`graspplan.plots.report_figures.grasp_figure`) and the
flows' chart when the result kept its histories. For a batch folder (with ``summary.json``): a
summary page with a row per job, linking to one such page per job. plotly.js is embedded in each
page (no network, no CDN); plotly is imported inside the functions only.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np

from ..errors import SpecError
from ..limits import MAX_CONTACTS_BYTES
from ..result import write_atomic
from ..spec import read_text
from .canvas import css_colour, finger_colour
from .report_html import figure_html, length_unit, number_text
from .report_html import page as html_page
from .report_servo import SERVO_SCHEMA, servo_page
from .traces import check_result, surface_of_result, traces_from_document

#: 3-D views drawn on one page (each is a WebGL context; browsers allow about 16)
MAX_VIEWS = 8
SUMMARY_SCHEMA = "graspplan.batch/1"
def read_json(path: Path, what: str = "result file") -> dict:
    """A JSON file's data; a missing, unreadable or non-JSON file is a SpecError naming it."""
    text = read_text(path, MAX_CONTACTS_BYTES, what)
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise SpecError(path, "", f"not valid JSON (line {error.lineno})") from None


def grasp_status(document: dict, index: int) -> tuple[str, str]:
    """``(css class, text)`` of grasp ``index``'s certificate as re-checked by ``verify``."""
    from ..verify import ResultFormatError, verify_result

    grasp = document["grasps"][index]
    try:
        report = verify_result({**document, "grasps": [grasp]})
    except ResultFormatError as error:
        return "bad", f"not checkable: {error}"
    if not report.ok:
        return "bad", f"verify failed: {report.failure}"
    if report.uncertified:
        return "muted", "uncertified: " + report.uncertified[0].split(": ", 1)[-1]
    kind = (grasp.get("certificate") or {}).get("kind", "certificate")
    return "ok", f"{kind.replace('_', ' ')}: verified"


def _grasp_table(document: dict, statuses: list) -> str:
    grasps = document["grasps"]
    names = []
    for grasp in grasps:
        for name in (grasp.get("metrics") or {}):
            if name not in names:
                names.append(name)
    head = "".join(f"<th>{html.escape(n)}</th>" for n in ["rank", "quality", "force closure", "certificate", "converged"] + names)
    rows = []
    for index, grasp in enumerate(grasps):
        rank = grasp.get("rank", index + 1)
        quality = grasp.get("quality") or {}
        search = grasp.get("search") or {}
        converged = search.get("converged")
        reason = search.get("reason", "")
        cls, text = statuses[index]
        metrics = grasp.get("metrics") or {}
        cells = [
            f'<td><a href="#grasp-{rank}">{rank}</a></td>',
            f'<td class="num">{number_text(quality.get("value"))}</td>',
            f"<td>{number_text(grasp.get('force_closure'))}</td>",
            f'<td class="{cls}">{html.escape(text)}</td>',
            f"<td>{number_text(converged)}{' (' + html.escape(reason) + ')' if reason else ''}</td>",
        ] + [f'<td class="num">{number_text(metrics.get(n))}</td>' for n in names]
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(rows)}</table>"


def _contact_table(record: dict) -> str:
    rows = []
    for i, contact in enumerate(record["contacts"]):
        colour = css_colour(finger_colour(i))
        role = contact.get("role", "finger")
        rows.append(
            f'<tr><td><span class="swatch" style="background:{colour}"></span> {html.escape(str(role))} {i + 1}</td>'
            f"<td>{html.escape(str(np.round(contact['point'], 6).tolist()))}</td>"
            f"<td>{html.escape(str(np.round(contact['normal'], 6).tolist()))}</td>"
            f"<td>{html.escape(str(contact.get('model', '')))}</td><td>{number_text(contact.get('mu'))}</td></tr>"
        )
    return (
        "<table><tr><th>contact</th><th>point</th><th>outward normal</th><th>model</th><th>mu</th></tr>"
        + "".join(rows) + "</table>"
    )


def result_page(document: dict, file: str = "<result>", base_dir: Path | None = None, back: str | None = None) -> str:
    """The HTML page of one result document (``graspplan.result/1``).

    Parameters
    ----------
    document : dict
        As loaded from the result file.
    file : str
        The result file, named in errors.
    base_dir : Path, optional
        Folder that relative paths in the result's job (mesh files) start from.
    back : str, optional
        Link target of a "back to the batch summary" link.
    """
    from .report_figures import flow_figure, grasp_figure

    document = check_result(document, file)
    job, surface, template = surface_of_result(document, file, base_dir)
    data = traces_from_document(document, file, base_dir)
    paths = {}
    for trace in data.traces:
        if trace.rank is not None:
            parts = [p.points for p in trace.phases if p.points is not None]
            if parts:
                paths[trace.rank] = np.concatenate(parts)
    name = job.name or Path(file).stem
    statuses = [grasp_status(document, i) for i in range(len(document["grasps"]))]
    unit = length_unit(document)
    default_model = job.contacts.model if job.contacts is not None else None
    default_mu = job.contacts.mu if job.contacts is not None else None
    quality = document["grasps"][0].get("quality") or {}
    stats = document.get("stats") or {}
    parts = []
    if back:
        parts.append(f'<p><a href="{html.escape(back)}">&larr; batch summary</a></p>')
    parts.append(f"<h1>{html.escape(name)}</h1>")
    facts = [f"result <code>{html.escape(Path(file).name)}</code>",
             f"quality <b>{html.escape(str(quality.get('name', job.quality)))}</b> ({html.escape(str(quality.get('sense', '')))})",
             f"object: {html.escape(job.object.kind)}"]
    if stats:
        facts.append(", ".join(f"{html.escape(str(k))} {number_text(v)}" for k, v in stats.items() if not isinstance(v, (dict, list))))
    if document.get("version") or document.get("graspplan_version"):
        facts.append(f"graspplan {html.escape(str(document.get('version') or document.get('graspplan_version')))}")
    parts.append("<p>" + " &middot; ".join(facts) + "</p>")
    for note in (document.get("frame") or {}).get("mesh_repairs", []):
        parts.append(f'<p class="note">mesh: {html.escape(str(note))}</p>')
    parts.append(
        "<p class='muted'>Certificates are re-checked here with plain linear algebra (<code>graspplan verify</code>). "
        "In the 3-D views, arrows show the force each finger applies: into the object, along the inward normal; "
        "the translucent cones are the friction cones (every line of action the finger may push along). "
        "Drag to turn, scroll to zoom, click a legend entry to hide it.</p>"
    )
    parts.append("<h2>Ranked grasps</h2><div style=\"overflow-x: auto\">" + _grasp_table(document, statuses) + "</div>")
    for index, record in enumerate(document["grasps"]):
        rank = record.get("rank", index + 1)
        cls, text = statuses[index]
        value = (record.get("quality") or {}).get("value")
        parts.append(f'<h2 id="grasp-{rank}">Grasp {rank}: {html.escape(str(quality.get("name", "")))} = {number_text(value)}</h2>')
        parts.append(f'<p>certificate: <span class="{cls}">{html.escape(text)}</span>; force closure: {number_text(record.get("force_closure"))}</p>')
        parts.append(_contact_table(record))
        if index < MAX_VIEWS:
            figure = grasp_figure(surface, record, paths.get(rank), default_model, default_mu, unit)
            parts.append(figure_html(figure, f"grasp-{rank}-view"))
        else:
            parts.append(f"<p class='muted'>(3-D views are drawn for the first {MAX_VIEWS} grasps only.)</p>")
    flows = flow_figure(data)
    if flows is not None:
        parts.append("<h2>The flows</h2>")
        parts.append("<p class='muted'>Every start's flow in grey, the reported grasps' starts in colour.</p>")
        parts.append(figure_html(flows, "flows"))
    else:
        parts.append("<p class='muted'>The result holds no flow histories (run the job with <code>output.history: true</code> "
                     "for the flows' chart and the fingers' paths).</p>")
    return html_page(f"graspplan: {name}", "\n".join(parts), plotly_js=True)


def summary_page(summary: dict, links: dict, file: str = "summary.json") -> str:
    """The batch summary page: a row per job, linking to the job's page where there is one.

    ``links`` maps a row's ``result`` file name to the page it links to.
    """
    jobs = summary.get("jobs")
    if not isinstance(jobs, list):
        raise SpecError(file, "jobs", "not a batch summary (a list of jobs is needed)")
    columns = ["name", "kind", "status", "best_quality", "force_closure", "seconds", "error"]
    rows = []
    for index, row in enumerate(jobs):
        if not isinstance(row, dict):
            raise SpecError(file, f"jobs[{index}]", "a job row must be a mapping")
        cells = []
        for column in columns:
            value = row.get(column)
            text = "" if value is None else number_text(value)
            if column == "name" and row.get("result") in links:
                text = f'<a href="{html.escape(links[row["result"]])}">{text}</a>'
            cls = {"done": "ok", "skipped": "ok", "failed": "bad"}.get(str(value), "") if column == "status" else ""
            cells.append(f'<td class="{cls}">{text}</td>')
        rows.append("<tr>" + "".join(cells) + "</tr>")
    totals = summary.get("totals") or summary.get("counts") or {}
    facts = [f"{html.escape(str(k))}: {number_text(v)}" for k, v in (totals.items() if isinstance(totals, dict) else [])]
    body = (
        "<h1>graspplan batch</h1>"
        + (f"<p>{' &middot; '.join(facts)}</p>" if facts else "")
        + "<table><tr>" + "".join(f"<th>{c.replace('_', ' ')}</th>" for c in columns) + "</tr>" + "".join(rows) + "</table>"
        + "<p class='muted'>Each job's name links to its page (optimisation, fixture and servo results).</p>"
    )
    return html_page("graspplan batch summary", body, plotly_js=False)


def report_pages(source, output, base_dir: Path | None = None) -> dict:
    """Every page of a report, in memory: ``{path: html}``.

    ``source`` is a result file (one page, written to ``output``) or a batch folder with
    ``summary.json`` (the summary page at ``output``, and ``<output stem>-<result stem>.html`` beside
    it for every job whose result is a ``graspplan.result/1`` document).
    """
    source, output = Path(source), Path(output)
    if source.is_dir():
        summary_file = source / "summary.json"
        summary = read_json(summary_file, "batch summary")
        if not isinstance(summary, dict) or summary.get("schema") != SUMMARY_SCHEMA:
            found = summary.get("schema") if isinstance(summary, dict) else None
            raise SpecError(summary_file, "schema", f"not a graspplan batch summary (schema {found!r}, expected {SUMMARY_SCHEMA!r})")
        pages, links = {}, {}
        for row in summary.get("jobs") or []:
            result = row.get("result") if isinstance(row, dict) else None
            if not result or row.get("status") not in ("done", "skipped"):
                continue
            path = source / result
            document = read_json(path)
            schema = document.get("schema") if isinstance(document, dict) else None
            if schema not in PAGES:
                continue  # other documents get a row without a page
            page = output.with_name(f"{output.stem}-{Path(result).stem}.html")
            pages[page] = PAGES[schema](document, str(path), base_dir if base_dir is not None else _job_folder(row, source),
                                        back=output.name)
            links[result] = page.name
        pages[output] = summary_page(summary, links, str(summary_file))
        return pages
    document = read_json(source)
    schema = document.get("schema") if isinstance(document, dict) else None
    build = PAGES.get(schema, result_page)  # anything else is checked (and refused) as a result
    return {output: build(document, str(source), base_dir if base_dir is not None else source.parent)}


#: the page of each kind of document, by its schema
PAGES = {"graspplan.result/1": result_page, SERVO_SCHEMA: servo_page}


def _job_folder(row: dict, source: Path) -> Path:
    """Where a batch job's relative mesh paths start: its job file's folder, as the summary names it."""
    job_file = row.get("file")
    if isinstance(job_file, str) and job_file:
        folder = Path(job_file).parent
        return folder if folder.is_absolute() else Path.cwd() / folder
    return source


def write_report(source, output, base_dir: Path | None = None) -> list[Path]:
    """Build every page of :func:`report_pages`, then write each whole (or not at all)."""
    pages = report_pages(source, output, base_dir)
    for path, text in pages.items():
        write_atomic(path, text)
    return list(pages)
