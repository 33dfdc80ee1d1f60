"""Every robot built one way: robot_from_urdf_text from a URDF and its description."""

from __future__ import annotations

import pytest

import biped_pin
from biped_pin.robot.robots import (
    robot_files,
    robot_from_parameters,
    robot_from_urdf_file,
    robot_from_urdf_text,
)


def test_the_shipped_robots_rebuild_from_their_urdf_and_description(biped, rabbit):
    three = robot_from_urdf_text(biped.urdf_xml, biped.description)
    assert isinstance(three, biped_pin.ThreeLinkBiped)  # its params come back with it
    assert three.params == biped.params
    assert three.urdf_xml == biped.urdf_xml
    other = robot_from_urdf_text(rabbit.urdf_xml, rabbit.description)
    assert type(other) is biped_pin.PlanarBiped
    assert other.description == rabbit.description and other.nq == rabbit.nq


def test_a_urdf_file_gives_the_same_robot_as_the_class(biped):
    urdf, _ = biped_pin.shipped_robot_files("three_link")
    loaded = robot_from_urdf_file(urdf, biped_pin.three_link_description())
    assert loaded.params == biped_pin.ThreeLinkBiped(urdf).params
    assert loaded.source == str(urdf)


def test_both_robots_parameters_give_their_files_and_robot():
    heavy = biped_pin.BipedParameters(torso_mass=12.0)
    urdf, description, gravity = robot_files(heavy)
    assert urdf == biped_pin.three_link_urdf(heavy) and gravity == heavy.gravity
    assert description == biped_pin.three_link_description()
    assert robot_from_parameters(heavy).params == heavy
    light = biped_pin.RabbitParameters()
    urdf, description, _ = robot_files(light)
    assert urdf == biped_pin.rabbit_urdf(light)
    assert description == biped_pin.rabbit_description(light)
    assert robot_from_parameters(light).description == biped_pin.rabbit(light).description


def test_bad_input_is_a_model_error():
    with pytest.raises(biped_pin.ModelError, match="RabbitParameters"):
        robot_files({"torso_mass": 12.0})
    with pytest.raises(biped_pin.ModelError, match="URDF XML text"):
        robot_from_urdf_text(b"<robot/>", biped_pin.three_link_description())  # type: ignore
    with pytest.raises(biped_pin.ModelError, match="file path"):
        robot_from_urdf_file(3, biped_pin.three_link_description())  # type: ignore[arg-type]
