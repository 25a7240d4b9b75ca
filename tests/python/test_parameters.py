"""The parameter table is the single source of the schema and the docs."""

from pathlib import Path

from contactroll import parameters as P
from contactroll.scenario import EXCITATION_MODELS, Scenario

ROOT = Path(__file__).resolve().parents[2]


def test_docs_parameters_md_is_generated_from_the_table():
    text = (ROOT / "docs" / "parameters.md").read_text(encoding="utf-8")
    assert text == P.parameters_markdown(), (
        "docs/parameters.md is stale: regenerate it with "
        "python -c \"import contactroll.parameters as p; print(p.parameters_markdown(), end='')\""
        " > docs/parameters.md"
    )


def test_every_parameter_has_a_description_and_a_unit_or_a_type():
    for p in P.PARAMETERS:
        assert p.description and "\n" not in p.description, p.name
        assert p.kind in {
            "float",
            "int",
            "bool",
            "str",
            "choice",
            "float_list",
            "window",
            "windows",
            "band",
        }, p.name
        if p.kind in {"float", "float_list", "window", "windows", "band"}:
            assert p.unit and p.range is not None, p.name


def test_runtime_writable_drive_parameters_are_the_operator_set_points():
    names = {p.name for p in P.runtime_writable()}
    assert names == {
        "drive.force_set",
        "drive.damping_constant",
        "drive.damping_enabled",
        "drive.force_ramp",
    }


def test_schema_sections_have_exactly_the_fields_of_the_table():
    for section in ("time", "record", "winding", "nip", "plant", "drive", "initial"):
        model = Scenario.model_fields[section].annotation
        assert list(model.model_fields) == [p.key for p in P.section_parameters(section)]
    for kind, model in EXCITATION_MODELS.items():
        assert set(model.model_fields) == {p.key for p in P.excitation_parameters(kind)}


def test_range_notation_and_membership():
    r = P.Range(0.0, 2.0, min_closed=False, max_closed=True)
    assert str(r) == "(0, 2]"
    assert not r.contains(0.0) and r.contains(2.0) and not r.contains(float("nan"))
    assert P.Range(0.0, float("inf"), True, True).contains(float("inf"))
    assert not P.Range(0.0, float("inf"), True, False).contains(float("inf"))
