"""Unit tests of the object catalogue (config/objects.yaml) and its validation."""

import pytest
import yaml

from tiago_routine.errors import ConfigError
from tiago_routine.models.object_catalog import load_catalog


def test_default_catalogue_matches_the_world_facts():
    catalog = load_catalog()
    assert catalog.ids == (1, 2, 3, 4, 5, 6, 7)
    assert catalog.pickable_ids == (1, 2, 3)
    assert catalog.tag_family == "tag36h11"
    assert catalog.tag_black_fraction == pytest.approx(0.8)
    assert (catalog[1].colour, catalog[2].colour, catalog[3].colour) == ("blue", "green", "red")
    assert catalog[2].tag_face == "slope"
    assert all(catalog[i].tag_size == pytest.approx(0.026) for i in (1, 2, 3))
    assert all(catalog[i].tag_size == pytest.approx(0.052) for i in (4, 5, 6, 7))
    assert catalog[4].dimensions == {"circumradius": 0.05, "height": 0.20}
    assert catalog.by_name("red_cube").id == 3


def test_unknown_id_names_the_known_ones():
    with pytest.raises(KeyError, match=r"known ids: \(1, 2"):
        load_catalog()[9]


def _write(tmp_path, objects):
    path = tmp_path / "objects.yaml"
    path.write_text(yaml.safe_dump({"objects": objects}))
    return path


GOOD = {
    "id": 1,
    "name": "a",
    "role": "object",
    "colour": "red",
    "shape": "box",
    "size": [0.05, 0.05, 0.05],
    "mass": 0.5,
    "tag_size": 0.026,
    "tag_face": "top",
}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"shape": "sphere"}, "shape 'sphere'"),
        ({"role": "target"}, "role 'target'"),
        ({"tag_face": "side"}, "tag_face 'side'"),
        ({"mass": 0}, "mass must be positive"),
        ({"shape": "hexagonal_prism"}, r"needs \['circumradius', 'height'\]"),
    ],
)
def test_bad_entries_are_named(tmp_path, change, message):
    with pytest.raises(ConfigError, match=message) as info:
        load_catalog(_write(tmp_path, [GOOD, {**GOOD, "id": 2, **change}]))
    assert "objects[1]" in str(info.value)


def test_missing_field_and_duplicate_id(tmp_path):
    incomplete = {k: v for k, v in GOOD.items() if k != "colour"}
    with pytest.raises(ConfigError, match=r"missing field\(s\) \['colour'\]"):
        load_catalog(_write(tmp_path, [incomplete]))
    with pytest.raises(ConfigError, match=r"duplicate ids \[1\]"):
        load_catalog(_write(tmp_path, [GOOD, GOOD]))
