"""The package's URDF reader and writer (robot/urdf_xml.py) against yourdfpy, an independent
implementation of both: every URDF at hand reads to the same elements, and the writers' output is
yourdfpy's, byte for byte."""

from __future__ import annotations

import importlib.metadata
import math
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

import biped_pin
from biped_pin.robot import urdf_xml
from biped_pin.robot.urdf_xml import URDFSyntaxError, read_robot, rpy_matrix

yourdfpy = pytest.importorskip("yourdfpy")  # in the 'test' extra

DATA = Path(__file__).resolve().parent / "data"


def _erd_urdfs(limit: int = 40) -> list[Path]:
    """URDFs of example-robot-data (real robots with rotated frames), if it is installed."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return []
    files = [Path(dist.locate_file(f)) for f in dist.files or () if str(f).endswith(".urdf")]
    return sorted(files)[:limit]


def _urdf_texts() -> list[tuple[str, str]]:
    texts = [
        ("three_link", biped_pin.three_link_urdf()),
        ("rabbit", biped_pin.rabbit_urdf()),
        ("rabbit_variant", biped_pin.rabbit_urdf(biped_pin.RabbitParameters(torso_mass=14.0))),
        ("three_link_variant", biped_pin.three_link_urdf(biped_pin.BipedParameters(leg_mass=6.0))),
    ]
    texts += [(p.name, p.read_text(encoding="utf-8")) for p in sorted(DATA.glob("*.urdf"))]
    texts += [(p.name, p.read_text(encoding="utf-8")) for p in _erd_urdfs()]
    return texts


def _tree(xml: str):
    parser = etree.XMLParser(huge_tree=True, remove_comments=True, resolve_entities=False)
    return etree.fromstring(xml.encode("utf-8"), parser)


def _theirs(xml: str):
    return yourdfpy.URDF.load(
        __import__("io").BytesIO(xml.encode("utf-8")), build_scene_graph=False, load_meshes=False
    ).robot


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return np.allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float), rtol=0, atol=1e-15)


@pytest.mark.parametrize(("name", "xml"), _urdf_texts(), ids=[n for n, _ in _urdf_texts()])
def test_every_urdf_reads_as_yourdfpy_reads_it(name, xml):
    ours, theirs = read_robot(_tree(xml)), _theirs(xml)
    assert ours.name == theirs.name
    assert [link.name for link in ours.links] == [link.name for link in theirs.links]
    for mine, other in zip(ours.links, theirs.links, strict=True):
        if other.inertial is None:
            assert mine.inertial is None, mine.name
            continue
        assert _same(mine.inertial.origin, other.inertial.origin), mine.name
        assert mine.inertial.mass == other.inertial.mass, mine.name
        assert _same(mine.inertial.inertia, other.inertial.inertia), mine.name
    assert [j.name for j in ours.joints] == [j.name for j in theirs.joints]
    for mine, other in zip(ours.joints, theirs.joints, strict=True):
        assert (mine.type, mine.parent, mine.child) == (other.type, other.parent, other.child)
        assert _same(mine.origin, other.origin), mine.name
        assert _same(mine.axis, other.axis), mine.name
        if other.limit is None:
            assert mine.limit is None
        else:
            for key in ("lower", "upper", "effort", "velocity"):
                assert getattr(mine.limit, key) == getattr(other.limit, key), (mine.name, key)


@pytest.mark.parametrize(
    "params",
    [
        biped_pin.RabbitParameters(),
        biped_pin.RabbitParameters(shin_mass=3.5, thigh_com=0.13, torso_inertia=1.2345678901),
    ],
)
def test_the_writers_write_what_yourdfpy_writes_of_the_same_robot(params):
    """yourdfpy reads RABBIT's URDF and writes it back: the same bytes. (The 3-link URDF has
    fixed joints, which yourdfpy writes back with its default axis; the shipped file, which
    yourdfpy's writer made, pins its bytes in the next test.)"""
    xml = biped_pin.rabbit_urdf(params)
    robot = yourdfpy.URDF.load(
        __import__("io").BytesIO(xml.encode("utf-8")), build_scene_graph=False, load_meshes=False
    )
    tree = robot.write_xml()
    theirs = etree.tostring(tree, pretty_print=True, xml_declaration=True, encoding="UTF-8")
    assert xml == theirs.decode()


def test_the_shipped_files_are_the_writers_output():
    data = Path(biped_pin.__file__).resolve().parent / "data"
    assert (data / "rabbit.urdf").read_text(encoding="utf-8") == biped_pin.rabbit_urdf()
    assert (data / "three_link_biped.urdf").read_text(encoding="utf-8") == (
        biped_pin.three_link_urdf()
    )


@pytest.mark.parametrize(
    "rpy", [(0.0, 0.0, 0.0), (0.3, -1.1, 2.0), (math.pi, 0.0, 0.0), (0.0, math.pi / 2, 0.1)]
)
def test_rpy_is_roll_then_pitch_then_yaw_about_fixed_axes(rpy):
    def rx(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    def ry(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    def rz(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    roll, pitch, yaw = rpy
    expected = rz(yaw) @ ry(pitch) @ rx(roll)
    assert np.allclose(rpy_matrix(*rpy), expected, atol=1e-15)


@pytest.mark.parametrize(
    ("snippet", "needle"),
    [
        ('<link name="a"><inertial><origin xyz="0 0"/></inertial></link>', "three numbers"),
        ('<link name="a"><inertial><mass value="heavy"/></inertial></link>', "is not a number"),
        ('<link name="a"><inertial><origin rpy="inf 0 0"/></inertial></link>', "not finite"),
        ('<link name="a"/><link name="b"/><joint name="j" type="fixed"><child link="b"/></joint>',
         "no <parent link=...>"),
        ("<link/>", "a <link> has no name"),
        ('<link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/>'
         '<child link="b"/><axis xyz="0 1 x"/></joint>', "axis xyz> must be numbers"),
    ],
)  # fmt: skip
def test_a_malformed_element_is_named(snippet, needle):
    with pytest.raises(URDFSyntaxError, match=needle.replace("three", "3")):
        read_robot(_tree(f'<robot name="r">{snippet}</robot>'))


def test_a_root_that_is_not_robot_is_refused():
    with pytest.raises(URDFSyntaxError, match="not <robot name"):
        read_robot(_tree("<sdf/>"))
    with pytest.raises(URDFSyntaxError, match="not <robot name"):
        read_robot(_tree("<robot/>"))


def test_the_writer_helpers_are_reused_by_the_writers():
    assert urdf_xml.limit(1.0, 2.0) == {"effort": "1.0", "velocity": "2.0"}


def test_a_malformed_element_is_the_packages_error_naming_it_not_the_root():
    xml = '<robot name="r"><link name="a"><inertial><mass value="heavy"/></inertial></link></robot>'
    with pytest.raises(biped_pin.ModelError) as err:
        biped_pin.robot.urdf.parse_urdf(xml, "my.urdf")
    assert "link 'a': <inertial> <mass> value='heavy' is not a number" in str(err.value)
    assert "root element" not in str(err.value)  # the root is fine
