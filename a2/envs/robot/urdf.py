"""The chest models of the robot tasks, generated as URDF text (no asset files)."""

from __future__ import annotations


def box_link(name: str, size, xyz, rgba) -> str:
    """URDF ``<visual>`` + ``<collision>`` pair of one box (helper of the chest models)."""
    s = " ".join(f"{v:.4f}" for v in size)
    o = " ".join(f"{v:.4f}" for v in xyz)
    c = " ".join(f"{v:.3f}" for v in rgba)
    return (
        f'<visual name="{name}"><origin xyz="{o}"/><geometry><box size="{s}"/></geometry>'
        f'<material name="{name}_m"><color rgba="{c}"/></material></visual>'
        f'<collision name="{name}"><origin xyz="{o}"/><geometry><box size="{s}"/></geometry></collision>'
    )


def sliding_chest_urdf(name: str, body_xml: str, part: str, part_xml: str, part_com: tuple,
                       part_inertia: tuple, joint: str, travel: float) -> str:
    """URDF of a fixed chest body with one part (door or lid) on a prismatic joint along +y.

    ``part_com`` is the part's centre of mass, ``part_inertia`` its (ixx, iyy, izz);
    the joint runs from 0 (closed) to ``travel`` (open). Both chest tasks use it.
    """
    com = " ".join(f"{v:.4f}" for v in part_com)
    ixx, iyy, izz = part_inertia
    return f"""<?xml version="1.0"?>
<robot name="{name}">
  <link name="body">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    {body_xml}
  </link>
  <link name="{part}">
    <inertial><origin xyz="{com}"/><mass value="0.2"/>
      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>
    {part_xml}
  </link>
  <joint name="{joint}" type="prismatic">
    <parent link="body"/><child link="{part}"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="{travel}" effort="100" velocity="5"/>
  </joint>
</robot>
"""
