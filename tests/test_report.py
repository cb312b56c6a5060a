"""The report's own checks."""

from symhop.report import table_problems


def test_a_stray_pipe_in_a_table_cell_is_reported():
    good = "| a | b |\n|---|---|\n| x | y |\n"
    bad = "| a | b |\n|---|---|\n| x | stroke |u| <= 1 |\n"
    assert table_problems(good) == []
    problems = table_problems(bad)
    assert len(problems) == 1 and "row 3 has 4 cells, its header 2" in problems[0]


# -- the report folder: whole or not at all ---------------------------------------------

import types  # noqa: E402

import pytest  # noqa: E402

from symhop.io import write_text  # noqa: E402
from symhop.report import Finding, Section, build_report, read_index  # noqa: E402


def _fake_sections(stop_in: str | None = None, tag: str = "v1"):
    """Two quick sections; the one named ``stop_in`` is 'interrupted' (Ctrl-C) mid-way."""
    def make(name, order):
        def build(out, progress):
            write_text(out / f"{name}.png", f"{name} {tag}")
            if name == stop_in:
                raise KeyboardInterrupt
            return Section(f"Section {name}", f"Long page of {name} ({tag}).", [f"{name}.png"],
                           summary=f"{name}: key figure 42 ({tag}).",
                           findings=(Finding(f"claim of {name}", "refuted", f"{name}.md"),))
        return types.SimpleNamespace(ORDER=order, build=build)
    mods = {"alpha": make("alpha", 1), "beta": make("beta", 2)}
    return mods.__getitem__


def _quiet(message):
    pass


def test_an_interrupted_report_leaves_the_previous_one_and_a_rerun_completes(tmp_path):
    out = tmp_path / "reports"
    build_report(out, ("alpha", "beta"), _quiet, _fake_sections(tag="v1"))
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(KeyboardInterrupt):
        build_report(out, ("alpha", "beta"), _quiet, _fake_sections("beta", tag="v2"))
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["reports"]  # no staging left
    build_report(out, ("alpha", "beta"), _quiet, _fake_sections(tag="v2"))
    readme = (out / "README.md").read_text()
    assert "alpha: key figure 42 (v2)" in readme and "beta: key figure 42 (v2)" in readme
    assert (out / "beta.png").read_text() == "beta v2"


def test_the_readme_leads_with_the_findings_and_links_each_page(tmp_path):
    out = tmp_path / "reports"
    build_report(out, ("alpha", "beta"), _quiet, _fake_sections())
    lines = (out / "README.md").read_text().splitlines()
    table = lines.index("| claim | verdict | evidence |")
    assert table < 12  # on the first screen
    assert lines[table + 2] == "| claim of alpha | refuted | [alpha.md](alpha.md) |"
    assert (out / "alpha.md").read_text().startswith("# Section alpha\n\nLong page of alpha")
    assert "Details: [beta.md](beta.md)" in lines


def test_only_rebuilds_the_named_sections_and_keeps_the_others(tmp_path):
    out = tmp_path / "reports"
    build_report(out, ("alpha", "beta"), _quiet, _fake_sections(tag="v1"))
    build_report(out, ("beta",), _quiet, _fake_sections(tag="v2"))
    assert list(read_index(out)) == ["alpha", "beta"]
    readme = (out / "README.md").read_text()
    assert "alpha: key figure 42 (v1)" in readme and "beta: key figure 42 (v2)" in readme
    assert (out / "alpha.png").read_text() == "alpha v1"


def _model_sections():
    """One section that runs on any model, as ``orbit`` does."""
    def build_model(out, progress, spec):
        return Section(f"Orbit of model {spec.name}", f"page of {spec.name}", [],
                       summary=f"{spec.name}: stable")
    mod = types.SimpleNamespace(ORDER=1, build=lambda out, progress: None,
                                build_model=build_model)
    return {"orbit": mod}.__getitem__


def _spec(name, description):
    return types.SimpleNamespace(name=name, description=description,
                                 system=types.SimpleNamespace(name=name))


def test_the_report_of_a_model_speaks_of_that_model(tmp_path):
    out = tmp_path / "my-report"
    build_report(out, ("orbit",), _quiet, _model_sections(),
                 spec=_spec("kicked_ball", "a ball kicked at every impact"))
    intro = " ".join((out / "README.md").read_text().split("## Findings")[0].split())
    assert "The model is `kicked_ball` (a ball kicked at every impact)." in intro
    assert "hopper" not in intro and "docs/model.md" not in intro
    assert "`symhop report`" in intro and "make report" not in intro


def test_a_report_of_the_hopper_and_a_model_names_both():
    from symhop.report.readme import intro

    hopper = {"core": {"title": "Model and runs"}}
    assert intro(hopper).count("four-spring hopper") == 1  # the hopper's report as before
    mixed = intro({**hopper, "orbit-slip": {"title": "Orbit of model slip", "model": "slip",
                                            "model_description": "planar SLIP runner"}})
    assert "the four-spring hopper" in mixed and "(Model and runs)" in mixed
    assert "model `slip` (planar SLIP runner) (Orbit of model slip)" in mixed


# -- figures read at a glance ------------------------------------------------------------

def _captured(monkeypatch, module):
    """Figures that ``module`` saves, kept open for inspection instead of written."""
    figures = []
    monkeypatch.setattr(module, "save_figure", lambda fig, path, dpi=120: figures.append(fig))
    return figures


def test_the_contact_axis_names_the_modes_it_shows():
    import numpy as np

    from symhop.hopper import build_hopper
    from symhop.plots import plot_contacts, plt

    hopper = build_hopper()
    names = [m.name for m in hopper.system.modes]
    modes = np.array([names.index("flight"), names.index("l1"), names.index("l1+l2+r1+r2")])
    fig, ax = plt.subplots()
    plot_contacts(ax, hopper, [(hopper, np.arange(3.0), modes, {})])
    assert [t.get_text() for t in ax.get_yticklabels()] == [
        "flight (4)", "l1 (3)", "l1+l2+r1+r2 (1)"]
    plt.close(fig)


def test_legends_sit_outside_the_axes():
    from symhop.plots import legend_outside, plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], label="data")
    legend_outside(ax)
    fig.canvas.draw()
    box, legend = ax.get_window_extent(), ax.get_legend().get_window_extent()
    assert legend.x0 >= box.x1  # right of the axes: it cannot hide a curve
    plt.close(fig)


def test_sweep_axes_carry_the_parameters_unit(monkeypatch):
    import types

    import numpy as np

    import certify.orbit.figures as figures
    from certify.orbit.model import ParamSweep

    shown = _captured(monkeypatch, figures)
    cells = [types.SimpleNamespace(moduli=[0.5], spectral_radius=0.5)] * 2
    figures.plot_sweep(ParamSweep("symhop", "K_E", np.array([0.004, 0.006]), cells, 0.0, "x",
                                  "hopper", "apex", "s"),
                       "unused.png", default=0.005)
    ax = shown[0].axes[0]
    assert ax.get_xlabel() == "K_E [s]" and "default 0.005" in ax.get_legend_handles_labels()[1]


def test_the_energy_panels_define_what_they_plot(monkeypatch):
    import symhop.report.experiment_figures as figures
    from symhop.experiments import TESTS, run_test

    shown = _captured(monkeypatch, figures)
    run = run_test(TESTS[1], "symhop", t_end=0.05)
    figures.plot_paper_layout([run], "unused.png", "test")
    labels = " ".join(ax.get_ylabel() for ax in shown[0].axes)
    assert "V_{T1} = \\frac{I}{2M}\\dot\\theta^2" in labels
    assert "V_{T2} = \\frac{I}{2M}\\dot\\phi^2" in labels and "V_{LC}" in labels


def test_the_core_section_draws_no_two_identical_figures_and_names_psi(tmp_path, monkeypatch):
    import hashlib

    import symhop.plots as plots
    from symhop.report import core

    titles = []
    save = plots.save_figure

    def keep_title(fig, path, dpi=120):
        titles.append(fig._suptitle.get_text())
        return save(fig, path, dpi)

    monkeypatch.setattr(plots, "save_figure", keep_title)
    section = core.build(tmp_path, lambda message: None)
    digests = {hashlib.sha256((tmp_path / f).read_bytes()).hexdigest() for f in section.files}
    assert len(digests) == len(section.files)
    paper = [t for t in titles if "paper law" in t]
    assert paper and "psi = sign" in paper[0] and "psi = sat" in paper[0]
    assert section.summary and section.findings


# -- the committed report ----------------------------------------------------------------

def _reports():
    from pathlib import Path

    return Path(__file__).resolve().parent.parent / "reports"


def test_the_committed_report_is_short_and_leads_with_its_findings():
    lines = (_reports() / "README.md").read_text().splitlines()
    assert len(lines) <= 250
    assert "## Findings" in lines[:12]


def test_every_link_of_the_committed_report_resolves_inside_the_repository():
    import re

    root = _reports().parent
    for page in _reports().glob("*.md"):
        text = page.read_text()
        assert "MODEL.md" not in text, page.name  # the docs restate the model: docs/model.md
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
            if target.startswith(("http://", "https://")):
                continue
            path = (page.parent / target).resolve()
            assert path.exists() and root in path.parents, f"{page.name}: {target}"


def test_no_two_figures_of_the_committed_report_are_identical():
    import hashlib

    digests = {}
    for png in sorted(_reports().glob("*.png")):
        digest = hashlib.sha256(png.read_bytes()).hexdigest()
        assert digest not in digests, f"{png.name} is a copy of {digests.get(digest)}"
        digests[digest] = png.name
