"""The generated docs: every generated page, table and number in prose agrees with what
its generator gives from the committed results (``python -m psph.studies.pages
--check``), and a number changed by hand in a copy of the pages is caught.

No simulation runs here: the generators read ``docs/results/`` only.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from psph.studies.pages import build, spans
from psph.studies.results import CHECKOUT, RESULTS, read_csv

PAGES = ["README.md", *(f"docs/{p.name}" for p in (CHECKOUT / "docs").glob("*.md"))]


@pytest.fixture(scope="module")
def generated():
    return build.generate()


@pytest.fixture
def copy(tmp_path):
    """A copy of the checkout's pages (not of the results) to plant changes in."""
    for page in PAGES:
        (tmp_path / page).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(CHECKOUT / page, tmp_path / page)
    return tmp_path


def plant(root: Path, page: str, old: str, new: str) -> None:
    text = (root / page).read_text()
    assert text.count(old) == 1, f"{old!r} is not once in {page}"
    (root / page).write_text(text.replace(old, new))


def test_the_generated_docs_are_up_to_date(generated):
    assert build.check(CHECKOUT, generated) == []


def test_the_copy_is_up_to_date_before_a_change(copy, generated):
    assert build.check(copy, generated) == []


def test_a_changed_number_in_the_numerics_table_is_caught(copy, generated):
    plant(copy, "docs/numerics.md", "| cubic_spline | 1.5 | RKPM | +1.73e-02 | 9.01 |",
          "| cubic_spline | 1.5 | RKPM | +1.74e-02 | 9.01 |")
    (problem,) = build.check(copy, generated)
    assert problem.startswith("docs/numerics.md: hard_spectra:") and "+1.74e-02" in problem


def test_a_changed_number_in_laser_model_prose_is_caught(copy, generated):
    plant(copy, "docs/laser-model.md", "<!-- generated: front_velocity -->3.8<!-- end -->",
          "<!-- generated: front_velocity -->3.9<!-- end -->")
    plant(copy, "docs/laser-model.md", "<!-- generated: default_203k -->16.6<!-- end -->",
          "<!-- generated: default_203k -->17.0<!-- end -->")
    problems = build.check(copy, generated)
    assert len(problems) == 2
    assert {p.split(":")[1].strip() for p in problems} == {"front_velocity", "default_203k"}


def test_a_changed_number_in_the_readme_sample_is_caught(copy, generated):
    plant(copy, "README.md", "removed volume 26.74 %", "removed volume 26.82 %")
    (problem,) = build.check(copy, generated)
    assert problem.startswith("README.md: main_job:")


def test_a_changed_whole_page_is_caught(copy, generated):
    text = (copy / "docs/performance.md").read_text()
    number = re.search(r"\d+\.\d+ s", text).group(0)
    (copy / "docs/performance.md").write_text(text.replace(number, "9" + number, 1))
    (problem, *_) = build.check(copy, generated)
    assert problem.startswith("docs/performance.md: page")


def test_hand_written_prose_around_the_spans_is_the_page_own(copy, generated):
    plant(copy, "docs/laser-model.md", "Three differences stand out.",
          "Three differences stand out, as before.")
    assert build.check(copy, generated) == []


def test_a_span_the_page_lost_is_caught(copy, generated):
    plant(copy, "docs/laser-model.md", "<!-- generated: rkc_steps -->17<!-- end -->", "17")
    (problem,) = build.check(copy, generated)
    assert "rkc_steps" in problem


def test_the_readme_sample_is_the_main_job_record():
    """The README's block is the committed record of ``mpirun -n 2 python -m psph``, and
    that record is of the code whose results are committed: its removed volume is the
    default configuration's in the 72-run study and the latest 27k benchmark."""
    record = (RESULTS / "main_job.txt").read_text()
    block = spans.spans((CHECKOUT / "README.md").read_text())["main_job"]
    assert block.strip() == "```\n" + record.strip("\n") + "\n```"
    assert record.startswith("laser_27k: FMFS inside, PSE on surfaces, wendland_quintic")
    removed = float(re.search(r"removed volume ([\d.]+) %", record).group(1))
    study = [r for r in read_csv(RESULTS / "laser_study.csv") if r["resolution"] == "27k"
             and r["scheme"] == "FMFS" and r["kernel"] == "wendland_quintic"
             and r["h_over_dx"] == 1.5]
    bench = [r for r in read_csv(RESULTS / "bench_laser.csv") if r["run"] == "27k"][-1]
    assert removed == round(study[0]["removed_volume_pct"], 2) == round(bench["removed_volume_pct"], 2)


def test_spans_fill_inline_and_block():
    text = "a <!-- generated: x -->1<!-- end --> b\n<!-- generated: t -->\n| old |\n<!-- end -->\n"
    assert spans.fill(text, {"x": "2", "t": "| new |"}) == (
        "a <!-- generated: x -->2<!-- end --> b\n<!-- generated: t -->\n| new |\n<!-- end -->\n")
    assert spans.differences(text, {"x": "1", "t": "| old |"}) == []
    with pytest.raises(KeyError):
        spans.fill(text, {"x": "2"})
    with pytest.raises(ValueError):
        spans.spans(text + "<!-- generated: x -->3<!-- end -->")


def test_the_command_fails_on_a_planted_change_and_writes_it_back(copy):
    command = [sys.executable, "-m", "psph.studies.pages", "--root", str(copy)]
    plant(copy, "README.md", "<!-- generated: main_job_particles -->26,691<!-- end -->",
          "<!-- generated: main_job_particles -->26,000<!-- end -->")
    proc = subprocess.run(command + ["--check"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and "main_job_particles" in proc.stdout, proc.stdout + proc.stderr
    proc = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "wrote README.md", proc.stdout
    assert (copy / "README.md").read_text() == (CHECKOUT / "README.md").read_text()


# What docs/laser-model.md may type: definitions and inputs, never a measured figure
# (spans.typed_numbers lists every other number outside the generated spans).
LASER_MODEL_DEFINITIONS = [
    # the seed's sections, equations, tables, figures, steps, list items
    r"sections 2, 3\.2 and 4\.2, tables 2 to 6", r"(section|eqs?\.|figure|step) \d+(\.\d+)?(-\d+)?",
    r"(?m)^\s*\d\. ",
    # formulas, keys and exact values in code spans
    r"exp\(-2 r\^2", r"a_L P_L / 2", r"n_z > 0", r"`c = 1`", r"cos k\.x_j - 1\)", r"`<= 0`",
    r"d / 2 sqrt", r"`n_z = 1`", r"1/e\^2", r"mode's \(0:",
    r"INTERIOR \(0\)|WALL \(1|SURFACE \(2|REMOVED \(3\)", r"26 nearest", r"exit status 3",
    # inputs: the study's h, dx, chi and configurations, ranks, cone angles, test settings
    r"\b1(\.25|\.5)? dx\b", r"\b(5|2\.5|1\.25)((, | to )(5|2\.5|1\.25))* um\b",
    r"(chi = |seed's |run at )0\.25", r"chi = 2 on", r"\b72(-configuration|-run| configurations)",
    r"all 72", r"36 configurations", r"1, 2, 3 and 4 ranks|N = 2, 3, 4|\b2(-rank| ranks)",
    r"half-angle 45 and 60 degrees|\b30 degrees", r"0\.95 times|1\.2 times|with 2 stages",
    r"1e-8 of the spectral radius",  # tests/test_hard_spectra.py's ROUND_OFF
    # the integrators' intervals and psph's settings (POWER_ITERATIONS, POWER_MARGIN, MARGIN)
    r"2 for Euler, 2\.785 for RK4", r"1\.05 P", r"60 steps", r"plus 10%",
]


def test_every_number_in_laser_model_prose_is_generated_or_a_definition():
    text = (CHECKOUT / "docs/laser-model.md").read_text()
    assert spans.typed_numbers(text, LASER_MODEL_DEFINITIONS) == []


def test_a_typed_figure_in_laser_model_prose_is_listed(copy):
    """A measured figure typed outside a span (here the ARPACK chi, its span dropped)."""
    text = (CHECKOUT / "docs/laser-model.md").read_text()
    value = spans.spans(text)["chi_arpack_27k"]
    plant(copy, "docs/laser-model.md", f"<!-- generated: chi_arpack_27k -->{value}<!-- end -->",
          value)
    (typed,) = spans.typed_numbers((copy / "docs/laser-model.md").read_text(),
                                   LASER_MODEL_DEFINITIONS)
    assert f": {value} in " in typed


def test_typed_numbers_skip_names_powers_and_spans():
    text = "laser_27k at 27k, 2h, dx^2, dx^3/2 <!-- generated: x -->0.5<!-- end --> 10x 1.6e-14 -3"
    assert [t.split(" in ")[0] for t in spans.typed_numbers(text)] == [
        "line 1: 10x", "line 1: 1.6e-14", "line 1: -3"]


def test_a_changed_stability_or_verification_figure_in_laser_model_is_caught(copy, generated):
    text = (copy / "docs/laser-model.md").read_text()
    for name in ("chi_arpack_27k", "fp_l2"):
        value = spans.spans(text)[name]
        plant(copy, "docs/laser-model.md", f"<!-- generated: {name} -->{value}<!-- end -->",
              f"<!-- generated: {name} -->9{value}<!-- end -->")
    problems = build.check(copy, generated)
    assert {p.split(":")[1].strip() for p in problems} == {"chi_arpack_27k", "fp_l2"}


def test_a_changed_number_in_laser_verification_is_caught(copy, generated):
    plant(copy, "docs/laser-verification.md", "| 0.563 | 0.500 |", "| 0.564 | 0.500 |")
    (problem, *_) = build.check(copy, generated)
    assert problem.startswith("docs/laser-verification.md: page") and "0.564" in problem


def test_the_stability_figures_are_of_the_main_job_operator():
    """The power-method chi that ``studies/stability_figures.py`` recorded for the 27k
    default operator is the one the main job's record prints."""
    from psph.studies.pages import laser_model, stability

    (row,) = [r for r in stability.record()["27k"] if r["scheme"] == "FMFS"
              and r["kernel"] == "wendland_quintic" and r["h_over_dx"] == 1.5]
    assert f"{row['chi_stable']:.3f}" == laser_model.spans()["chi_power_27k"]
