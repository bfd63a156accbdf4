"""The one schema home (dembody.io.schema): every input file reports a problem as
'path = value: what is allowed', and every loader raises the one `CaseError`."""

from typing import Annotated, Literal, Union

import pytest
from pydantic import Field, TypeAdapter, ValidationError, model_validator

from dembody.elevator import case as elevator_case
from dembody.io import case as io_case
from dembody.io import machine_spec
from dembody.io.schema import CaseError, Strict, format_validation_error, read_document


class Box(Strict):
    type: Literal["box"]
    size: float = Field(gt=0, le=2.0, description="m")


class Ball(Strict):
    type: Literal["ball"]
    radius: float = Field(gt=0)
    count: int | None = None
    mass: float | None = None

    @model_validator(mode="after")
    def _one(self):
        if (self.count is None) == (self.mass is None):
            raise ValueError("give exactly one of count, mass")
        return self


class Scene(Strict):
    shape: Annotated[Union[Box, Ball], Field(discriminator="type")]
    shapes: list[Annotated[Union[Box, Ball], Field(discriminator="type")]] = []


def problems(data, **kw) -> list[str]:
    with pytest.raises(ValidationError) as err:
        Scene.model_validate(data)
    return format_validation_error(err.value, **kw).splitlines()


def test_field_value_and_allowed_range_are_named():
    assert problems({"shape": {"type": "box", "size": 3.0}}, prefix="scene") == [
        "scene.shape.box.size = 3.0: Input should be less than or equal to 2"]


def test_unknown_field_and_section_rule_without_the_section_value():
    assert problems({"shape": {"type": "ball", "radius": 1.0, "count": 3, "colour": "red"}}) == [
        "shape.ball.colour = 'red': unknown field"]
    assert problems({"shape": {"type": "ball", "radius": 1.0}}) == ["shape.ball: give exactly one of count, mass"]


def test_unknown_and_missing_tags_list_or_name_the_discriminator():
    assert problems({"shape": {"type": "cone"}, "shapes": [{}]}) == [
        "shape.type = 'cone': unknown shape type; allowed: box, ball", "shapes.0: missing 'type'"]


def test_first_tag_is_dropped_on_request():
    with pytest.raises(ValidationError) as err:
        TypeAdapter(Annotated[Union[Box, Ball], Field(discriminator="type")]).validate_python(
            {"type": "box", "size": -1.0})
    assert format_validation_error(err.value, "shape", skip_tags=("box", "ball")) == (
        "shape.size = -1.0: Input should be greater than 0")


def test_long_values_are_shortened():
    (line,) = problems({"shape": {"type": "box", "size": "x" * 200}})
    assert line.startswith("shape.box.size = '" + "x" * 76 + "...: Input should be a valid number")


def test_read_document_errors(tmp_path):
    with pytest.raises(CaseError, match=r"case file '.*nowhere.yaml' does not exist"):
        read_document(tmp_path / "nowhere.yaml")
    bad = tmp_path / "bad.toml"
    bad.write_text("a = = 1")
    with pytest.raises(CaseError, match="is not valid TOML"):
        read_document(bad)
    listed = tmp_path / "list.yaml"
    listed.write_text("- 1\n- 2\n")
    with pytest.raises(CaseError, match="must hold a mapping of sections, got list"):
        read_document(listed)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert read_document(empty) == {}


def test_one_error_class_for_every_loader():
    assert io_case.CaseError is CaseError and elevator_case.CaseError is CaseError
    assert issubclass(machine_spec.MachineSpecError, CaseError)
