"""The plots and the HTML report of a study's results: the PNG files, the choice of designs to
draw, a page that loads nothing from the network, and that page rendered by headless Chromium."""

import dataclasses
import os
import re
import shutil
import struct
import subprocess

import numpy as np
import pytest

from kinematics import InputError
from kinematics.model import Anthropometry, mannequin
from kinematics.planning import PlannerSettings
from kinematics.scene import Scene
from moo.report.decision import ideal_distance, select_designs
from moo.report.display import objective_text, value_text
from moo.report.plots import make_plots, plot_design
from moo.report.report import interactive_front, render_html, report_from_folder, write_report
from moo.search.results import StudyResult
from moo.search.run import run_study
from moo.space import DesignSpace, Variable
from moo.study import Study, Task, plan_design
from tests.moo.browser import run_chromium
from tests.moo.small_study import LAYOUT as STUDY

CHROMIUM = "/usr/bin/chromium"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A tiny run of the RRR layout, its plots and its report, made once."""
    out = tmp_path_factory.mktemp("rrr_layout")
    result = run_study(STUDY, seed=1, pop_size=6, n_gen=2, n_jobs=1, out=out)
    plots = make_plots(result)
    report = write_report(result, plots=plots)
    return result, plots, report


def _png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path.name} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def _distinct_colours(path) -> int:
    import matplotlib.image

    pixels = matplotlib.image.imread(path)            # decodes the whole file: a truncated PNG fails here
    rgb = (np.asarray(pixels)[..., :3] * 255).astype(np.uint32).reshape(-1, 3)
    return len(np.unique((rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2]))


# --------------------------------------------------------------------------- the selected designs
def test_the_knee_and_the_extremes_are_front_designs_as_documented(run):
    result, _, _ = run
    front = list(result.front)
    chosen = select_designs(result)
    assert set(chosen) == {"knee"} | {f"best_{o}" for o in STUDY.objectives}
    assert all(i in front for i in chosen.values())
    # the knee: nearest the ideal point with each objective scaled over the front, best 0 .. worst 1
    sign = np.array([-1.0 if o in ("accessibility", "visibility") else 1.0 for o in STUDY.objectives])
    Fm = result.F[front] * sign
    span = np.where(np.ptp(Fm, axis=0) > 0, np.ptp(Fm, axis=0), 1.0)
    distance = np.linalg.norm((Fm - Fm.min(axis=0)) / span, axis=1)
    np.testing.assert_allclose(ideal_distance(result), distance)
    assert chosen["knee"] == front[int(np.argmin(distance))]
    for k, o in enumerate(STUDY.objectives):
        best = result.F[front, k].max() if o in ("accessibility", "visibility") else result.F[front, k].min()
        assert result.F[chosen[f"best_{o}"], k] == best


def test_a_picture_replans_the_design_as_it_was_evaluated(run):
    result, _, _ = run
    chosen = set(select_designs(result).values())          # the cheapest of them to plan again
    index = min(chosen, key=lambda i: sum(c["n_steps"] for c in result.breakdowns[i]))
    _, cases = plan_design(STUDY, result.X[index], result.seed)
    archived = {(c["label"], c["task"]): c for c in result.breakdowns[index]}
    for case in cases:
        stored = archived[(case.label, case.task)]
        assert (case.result.status.value, case.result.n_steps) == (stored["status"], stored["n_steps"])


# --------------------------------------------------------------------------- the plots
def test_every_plot_is_a_valid_png_of_sensible_size(run):
    result, plots, _ = run
    folder = result.out / "plots"
    pairs = [f"front_{a}_{b}.png" for i, a in enumerate(STUDY.objectives) for b in STUDY.objectives[i + 1:]]
    drivers = [f"driver_{name}.png" for name in STUDY.space.names]
    expected = ["objectives.png", "parallel.png", *pairs, "hypervolume.png", *drivers] + \
        [f"design_{label}.png" for label in select_designs(result)]
    assert sorted(p.name for p in plots) == sorted(expected)
    for path in plots:
        assert path.parent == folder and path.is_file()
        width, height = _png_size(path)
        assert 500 <= width <= 3000 and 350 <= height <= 3000, (path.name, width, height)
        assert path.stat().st_size > 15_000, path.name
        assert _distinct_colours(path) > 40, f"{path.name} looks blank"


def test_the_designer_chooses_the_pairs(run, tmp_path):
    result, _, _ = run
    paths = make_plots(result, tmp_path / "mine", pairs=[("rula", "fatigue")], designs=False)
    assert [p.name for p in paths] == ["objectives.png", "parallel.png", "front_rula_fatigue.png", "hypervolume.png"] \
        + [f"driver_{name}.png" for name in STUDY.space.names]
    with pytest.raises(InputError, match="objective"):
        make_plots(result, tmp_path / "bad", pairs=[("rula", "comfort")], designs=False)
    with pytest.raises(InputError, match="two different"):
        make_plots(result, tmp_path / "bad", pairs=[("rula", "rula")], designs=False)


def shelf_scene(design: dict) -> Scene:
    pose = np.eye(4)
    pose[:3, 3] = (0.75, -0.2, design["shelf_z"])
    scene = Scene("shelf").add_box("shelf", (0.4, 0.6, 0.05), pose=pose)
    scene.add_target("part", (0.45, -0.25, design["shelf_z"] + 0.2))
    return scene


SHELF = Study(
    name="shelf <test>", description="Mannequins reach a part on a shelf & look at it",
    space=DesignSpace([Variable("shelf_z", 0.7, 1.3, unit="m")]), build_scene=shelf_scene,
    population=[mannequin(Anthropometry(1.755, 84.6, "male"), label="M50"),
                mannequin(Anthropometry(1.60, 60.0, "female"), label="F50")],
    tasks=[Task("reach", effector="right_hand", target="part", gaze="part", active=("spine", "neck", "right_arm"))],
    planner=PlannerSettings(step=0.04, eps=0.02),
)


def test_mannequin_designs_are_drawn_in_3d_and_a_folderless_result_still_reports(tmp_path):
    result = run_study(SHELF, seed=2, pop_size=4, n_gen=1, n_jobs=1, out=None)
    knee = select_designs(result)["knee"]
    picture = plot_design(result, knee, tmp_path / "knee.png", labels=["knee"])
    assert _png_size(picture)[0] >= 800 and _distinct_colours(picture) > 100
    with pytest.raises(InputError, match="results folder"):
        make_plots(result)
    report = write_report(result, tmp_path / "shelf.html")
    text = report.read_text()
    assert "shelf &lt;test&gt;" in text and "shelf <test>" not in text
    assert "No breakdown stored" not in text        # a run without a folder keeps every design's breakdown
    assert "the rounded values, evaluated again:" in text


# --------------------------------------------------------------------------- the report
def _outside_scripts(text: str) -> str:
    return re.sub(r"<script\b[^>]*>.*?</script>", "<script></script>", text, flags=re.S | re.I)


def test_the_report_is_one_self_contained_file(run):
    result, plots, report = run
    assert report == result.out / "report.html"
    text = report.read_text(encoding="utf-8")
    assert 1_000_000 < len(text) < 20_000_000           # plotly.js is inline: a few MB
    for tag in re.findall(r"<script\b[^>]*>", text, flags=re.I):
        assert "src" not in tag.lower(), tag              # no script loaded from anywhere
    markup = _outside_scripts(text)
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", markup, flags=re.I)
    assert not re.search(r"<link\b", markup, flags=re.I)
    assert not re.search(r"@import|url\(\s*[\"']?\s*(https?:)?//", text, flags=re.I)
    assert not re.search(r"<(iframe|object|embed)\b", markup, flags=re.I)
    images = re.findall(r"<img\b[^>]*>", markup)
    assert images and all('src="data:image/png;base64,' in img for img in images)
    embedded = {p.name for p in plots if not p.name.startswith("design_")}
    assert len(images) >= len(embedded) + len(set(select_designs(result).values()))
    assert "Plotly.newPlot" in text and "cedoErrors" in text


def test_the_report_shows_every_front_design_and_its_breakdown(run):
    result, _, report = run
    text = report.read_text(encoding="utf-8")
    for i in result.front:            # by the archive's id, values rounded to what a designer can build
        assert f'id="design-{result.number(i)}"' in text
        for v in STUDY.space.variables:
            assert f">{value_text(v, result.designs[i][v.name], unit=False)}<" in text
        for value in result.F[i]:
            assert f">{objective_text(value)}<" in text
    for heading in ("who", "reach", "RULA (final posture)", "fatigue (index 0-1)", "target seen", "interventions"):
        assert f"<th>{heading}</th>" in text
    for label in ("RRR(20,10,20)", "RRR(20,20,25)", "RRR(20,20,40)"):
        assert label in text
    for fact in (STUDY.name, STUDY.description, "seed", "hypervolume", "run time", "versions", "reach_destination"):
        assert fact in text.replace("&#x27;", "'")
    assert "knee point" in text and "accessibility (max)" in text


def test_the_interactive_front_hovers_every_design_with_its_variables_and_objectives(run):
    result, _, _ = run
    fig = interactive_front(result)
    hover = {}
    for trace in fig.data:
        for t in trace.text:
            hover[result.row_of(int(re.search(r"design #(\d+)", t).group(1)))] = t
    assert set(hover) == set(range(len(result.X)))
    for i, t in hover.items():
        for v in STUDY.space.variables:
            assert f"{v.name} = {value_text(v, result.designs[i][v.name])}" in t
        for o, value in zip(STUDY.objectives, result.F[i], strict=True):
            sense = "max" if o in ("accessibility", "visibility") else "min"
            assert f"{o} ({sense}) = {objective_text(value)}" in t
        assert ("(Pareto front)" in t) == (i in result.front)
    names = {trace.name for trace in fig.data}
    assert {"Pareto front", "knee point", "best on an objective", "all other evaluated designs"} <= names


def test_the_report_escapes_the_study_text(run, tmp_path):
    result, plots, _ = run
    study = dataclasses.replace(STUDY, description='<script>alert("x")</script> & <b>bold</b>')
    page = render_html(StudyResult(**{**result.__dict__, "study": study}), plots)
    assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; &lt;b&gt;bold&lt;/b&gt;" in page
    assert '<script>alert("x")' not in page and "<b>bold</b>" not in page


def test_a_report_from_a_results_folder(run, tmp_path):
    result, plots, report = run
    path = report_from_folder(result.out, STUDY, path=tmp_path / "again.html", plots=plots)
    text = path.read_text(encoding="utf-8")
    for i in result.front:
        assert f'id="design-{result.number(i)}"' in text
    strip = re.compile(r"written [0-9-]+ [0-9:]+ UTC|run time [0-9.]+ s|[0-9.]+ s</td>")
    assert strip.sub("", text) == strip.sub("", report.read_text(encoding="utf-8"))


# --------------------------------------------------------------------------- in a browser
def _need_chromium():
    if not os.path.exists(CHROMIUM):
        if os.environ.get("CI"):
            pytest.fail(f"{CHROMIUM} is missing: CI installs Debian's chromium package in .ci/run")
        pytest.skip(f"{CHROMIUM} is not installed (apt-get install chromium); CI runs this test")


def _chromium(profile, *args) -> subprocess.CompletedProcess:
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--disable-dev-shm-usage", "--hide-scrollbars", f"--user-data-dir={profile}",
           "--host-resolver-rules=MAP * ~NOTFOUND",       # no network: the page must not need it
           "--enable-logging=stderr", "--v=0", "--virtual-time-budget=10000", *args]
    return run_chromium(cmd)


def test_the_report_renders_in_headless_chromium_without_script_errors(run, tmp_path):
    _need_chromium()
    _, _, report = run
    url = report.resolve().as_uri()
    dom = _chromium(tmp_path / "profile-dom", "--dump-dom", url)
    assert dom.returncode == 0, dom.stderr[-2000:]
    body = re.search(r"<body\b[^>]*>", dom.stdout)
    assert body, dom.stderr[-2000:]
    body = body.group(0)
    assert 'data-cedo-loaded="1"' in body, body
    assert 'data-cedo-errors="0"' in body, body
    assert "Uncaught" not in dom.stderr, dom.stderr[-2000:]
    assert "plot-container" in dom.stdout and 'class="main-svg"' in dom.stdout   # plotly drew the front
    shot = tmp_path / "shot.png"
    taken = _chromium(tmp_path / "profile-shot", f"--screenshot={shot}", "--window-size=1280,2000", url)
    assert taken.returncode == 0 and shot.is_file(), taken.stderr[-2000:]
    assert _png_size(shot) == (1280, 2000)
    assert _distinct_colours(shot) > 300, "the screenshot looks blank"
    keep = os.environ.get("CEDO_KEEP_SCREENSHOT")
    if keep:
        shutil.copy(shot, keep)
