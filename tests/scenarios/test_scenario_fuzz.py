"""Corrupted scenario files: every one a ValueError naming the file, the field and the value."""

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from abc_env import load_scenario, random_scenario

DOCUMENTS = [
    load_scenario(name, n_robots=n).to_dict()
    for name, n in (("paper_o2", 2), ("paper_o8", 5), ("paper_o10", 10))
]
DOCUMENTS.append(random_scenario(4, 3, seed=1).replace(speed=(10.0, 11.0, 12.0, 13.0)).to_dict())
SPECIAL_NUMBERS = [10**400, 1e308, -1e308, math.nan, math.inf, -math.inf, 5e-324, 0, -1, -0.0]
_SCALARS_NO_NULL = (
    st.booleans()
    | st.text(max_size=6)
    | st.integers(-1000, 1000)
    | st.sampled_from(SPECIAL_NUMBERS)
    | st.floats()
)
_LIST_OF_TABLES = {"robots", "obstacles"}
OPTIONAL_KEYS = {"name", "robot_radius", "speed", "goal_tolerance", "max_steps", "obstacles"}


def junk(null: bool):
    scalars = (st.none() | _SCALARS_NO_NULL) if null else _SCALARS_NO_NULL
    return st.recursive(
        scalars,
        lambda inner: (
            st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner, max_size=2)
        ),
        max_leaves=5,
    )


def paths(node, prefix=()):
    """Every path into ``node``: tuples of keys and indices, the root first."""
    yield prefix
    children = (
        node.items()
        if isinstance(node, dict)
        else (enumerate(node) if isinstance(node, list) else ())
    )
    for key, child in children:
        yield from paths(child, (*prefix, key))


def get(node, path):
    for key in path:
        node = node[key]
    return node


def field_of(path):
    """The field the file names for ``path``: up to its last key (robots/obstacles: + index)."""
    keys = [k for k, part in enumerate(path) if isinstance(part, str)]
    if not keys:
        return ""
    end = keys[-1] + 1
    if path[keys[-1]] in _LIST_OF_TABLES and end < len(path):
        end += 1
    text = ""
    for part in path[:end]:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else part)
    return text


def toml_string(text):
    """A TOML basic string (JSON's escapes, astral characters and DEL as TOML wants them)."""
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def toml_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return (
            "nan"
            if math.isnan(value)
            else {math.inf: "inf", -math.inf: "-inf"}.get(value, repr(value))
        )
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{toml_string(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def write(document, tmp_path, suffix):
    path = tmp_path / f"corrupted_map{suffix}"
    if suffix == ".json":
        path.write_text(json.dumps(document), encoding="utf-8")
    else:
        path.write_text(
            "\n".join(f"{toml_string(k)} = {toml_value(v)}" for k, v in document.items()),
            encoding="utf-8",
        )
    return path


def shows(message, value):
    """Whether ``message`` shows ``value`` (as repr, or as the float it was read as)."""
    texts = {repr(value)}
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) < 1e300:
        texts.add(repr(float(value)))
    return any(text in message for text in texts)


def shows_part(message, value):
    """Whether ``message`` shows ``value`` or a part of it (an error names the first bad one)."""
    parts = value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
    return shows(message, value) or any(shows_part(message, part) for part in parts)


def ever_valid(path, value):
    """Whether ``value`` at ``path`` could make a valid scenario (a number or a name)."""
    if path == ("name",):
        return isinstance(value, str)
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    return number or (path == ("obstacles",) and value == [])


@st.composite
def corruptions(draw):
    """(document, suffix, how, path, value): a valid document with one corruption."""
    document = json.loads(json.dumps(draw(st.sampled_from(DOCUMENTS))))
    suffix = draw(st.sampled_from([".json", ".toml"]))
    every = [p for p in paths(document) if p or suffix == ".json"]
    path = draw(st.sampled_from(every))
    how = draw(st.sampled_from(["replace", "replace", "replace", "wrap", "delete", "add key"]))
    target = get(document, path)
    if how in ("delete", "add key") and not isinstance(target, dict):
        how = "replace"
    if how == "replace":
        value = draw(junk(null=suffix == ".json"))
        if not path and suffix == ".toml":
            value = {"junk": value}
    elif how == "wrap":
        value = [target]
    elif how == "delete":
        value = draw(st.sampled_from(sorted(target)))
        del target[value]
        return document, suffix, how, path, value
    else:
        value = "x_" + draw(st.text(max_size=5))
        target[value] = draw(junk(null=False))
        return document, suffix, how, path, value
    if path:
        get(document, path[:-1])[path[-1]] = value
    else:
        document = value
    return document, suffix, how, path, value


@settings(
    max_examples=400,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(corruption=corruptions())
def test_a_corrupted_file_is_a_value_error_naming_file_field_and_value(corruption, tmp_path):
    document, suffix, how, path, value = corruption
    file = write(document, tmp_path, suffix)
    try:
        load_scenario(file)
    except ValueError as error:
        message = str(error)
    else:
        optional = how == "delete" and not path and value in OPTIONAL_KEYS
        assert optional or (how == "replace" and ever_valid(path, value)), (how, path, value)
        return
    assert message.startswith(str(file)), message
    if how in ("delete", "add key"):
        assert field_of(path) in message and repr(value) in message, (how, path, value, message)
    elif how == "wrap":
        original = get(document, path)[0]
        assert field_of(path) in message and shows_part(message, original), (path, message)
    else:
        assert field_of(path) in message, (path, value, message)
        assert shows_part(message, value) or not path, (path, value, message)


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_a_file_that_is_not_utf8_names_the_file(tmp_path, suffix):
    path = tmp_path / f"latin1_map{suffix}"
    document = load_scenario("paper_o2", n_robots=2).to_dict()
    document["name"] = "carte é"
    text = (
        json.dumps(document, ensure_ascii=False)
        if suffix == ".json"
        else "\n".join(f"{toml_string(k)} = {toml_value(v)}" for k, v in document.items())
    )
    path.write_bytes(text.encode("latin-1"))
    with pytest.raises(ValueError, match=r"latin1_map.*not UTF-8"):
        load_scenario(path)


@pytest.mark.parametrize(
    ("field", "value", "shown"),
    [
        (("speed",), [{}], "speed: expected a number or 5 numbers, got [{}]"),
        (("speed",), [12.0, {}, 12.0, 12.0, 12.0], "speed[1]: expected a number, got {}"),
        (("robots", 2, "start"), None, "robots[2].start: expected [x, y], got None"),
        (("robots", 1, "goal", 0), "12", "robots[1].goal: expected [x, y] numbers, got ['12', "),
        (("obstacles", 0, "vertices", 1), [1e308, 3.0], "obstacles[0].vertices"),
        (("width",), 10**400, "width: " + repr(10**400) + " is too large for a float"),
        (("max_steps",), 2.5, "max_steps: expected an integer, got 2.5"),
        (("robots", 0, "start"), [1.0, math.nan], "robots[0].start: non-finite value"),
    ],
)
def test_examples_of_the_messages(tmp_path, field, value, shown):
    document = json.loads(json.dumps(DOCUMENTS[1]))
    get(document, field[:-1])[field[-1]] = value
    with pytest.raises(ValueError, match=r"corrupted_map\.json") as error:
        load_scenario(write(document, tmp_path, ".json"))
    assert str(error.value).startswith(str(tmp_path / "corrupted_map.json"))
    assert shown in str(error.value)
