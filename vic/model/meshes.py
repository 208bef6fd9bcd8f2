"""Meshes of a URDF as users have them: `package://NAME/...` (ROS descriptions), relative
paths and `file://` URIs, resolved to files, so that PyBullet (which finds `package://` only
through search paths) loads the robot and a log's copy of the URDF renders anywhere on this
machine."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from vic.model.urdf import UrdfError


def _package(name: str, urdf: Path, packages: tuple[Path, ...]) -> Path | None:
    """The folder of package `name`: one of `packages` or of the URDF's ancestors (its own
    description package) named NAME, or holding a folder NAME; `packages` first."""
    for folder in (*packages, *urdf.resolve().parents):
        if folder.name == name and folder.is_dir():
            return folder
        if (folder / name).is_dir():
            return folder / name
    return None


def resolve(uri: str, urdf: Path, packages: tuple[Path, ...] = ()) -> Path:
    """The file a mesh `uri` of `urdf` names; UrdfError naming both if there is none."""
    if uri.startswith("package://"):
        name, _, rest = uri[len("package://"):].partition("/")
        folder = _package(name, urdf, packages)
        path = folder / rest if folder is not None else None
        where = f"package {name!r} not found in [robot] packages nor above the URDF" \
            if folder is None else f"{path} does not exist"
    else:
        path = Path(uri[len("file://"):] if uri.startswith("file://") else uri)
        path = path if path.is_absolute() else urdf.parent / path
        where = f"{path} does not exist"
    if path is None or not path.is_file():
        raise UrdfError(f"{urdf}: mesh {uri!r}: {where}")
    return path.resolve()


def resolved_text(urdf: Path, packages: tuple[Path, ...] = ()) -> str:
    """The URDF's text with every mesh's filename an absolute path (the text as it is when
    it has no mesh)."""
    text = urdf.read_text()
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise UrdfError(f"{urdf}: cannot read URDF: {exc}") from None
    meshes = list(root.iter("mesh"))
    if not meshes:
        return text
    for mesh in meshes:
        mesh.set("filename", str(resolve(mesh.get("filename", ""), urdf, packages)))
    ET.indent(root)  # one element a line: PyBullet's parser fails on some very long lines
    return ET.tostring(root, encoding="unicode") + "\n"
