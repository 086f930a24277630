"""The robot's URDF as validation reads it: its links and joints, without Pinocchio.

`fcctl validate` answers without importing Pinocchio (docs/performance.md), yet a
`robot.urdf` that is not a URDF, or that lacks the flange the config names, must fail there
and not at the start of a run. So the file is read here with the standard library's expat
parser, for what the arm model (`fcctl.model.arm.load_arm`, through urdfdom) relies on: XML
with a `<robot>` root, named links, joints of a type the arm model takes, each between two
declared links, the links one tree. Every problem names its line in the URDF; the config's
checks locate it at the `robot.urdf` line of the config.

Entity declarations (a DOCTYPE with `<!ENTITY>`) are refused: a URDF has none, and entities
are how an XML file expands into gigabytes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from xml.parsers import expat

from fcctl.schema import format_bytes

#: Joint types the arm model takes (one coordinate each, nq = nv); `fixed` joints join links.
MOVABLE = ("revolute", "prismatic")
#: Largest URDF read [bytes]: a robot description with its inertias, not its meshes.
MAX_URDF_BYTES = 16 << 20


@dataclass(frozen=True)
class UrdfJoint:
    """A joint of the URDF and the line it is declared on."""

    name: str
    type: str
    parent: str
    child: str
    line: int


@dataclass(frozen=True)
class Urdf:
    """The links and joints of a URDF, in file order."""

    path: Path
    links: tuple[str, ...]
    joints: tuple[UrdfJoint, ...]

    @property
    def movable(self) -> tuple[UrdfJoint, ...]:
        """The joints that move: one coordinate of the arm each, in file order."""
        return tuple(j for j in self.joints if j.type in MOVABLE)

    @property
    def frames(self) -> tuple[str, ...]:
        """The names a frame of the arm model can have: every link and every joint."""
        return (*self.links, *(j.name for j in self.joints))


class UrdfError(Exception):
    """A URDF that the arm model could not use; `line` and `column` in the URDF (1-based)."""

    def __init__(self, message: str, line: int | None = None, column: int | None = None):
        super().__init__(message)
        self.message, self.line, self.column = message, line, column


def read_urdf(path: Path) -> Urdf:
    """Read the links and joints of the URDF at `path` and check they make an arm's tree.

    Raises:
        UrdfError: the file cannot be read, is not XML, is not a URDF, or its links and
            joints do not form one tree of supported joints.
    """
    try:
        with path.open("rb") as stream:
            data = stream.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise UrdfError(f"cannot read: {exc.strerror or exc}") from None
    if len(data) > MAX_URDF_BYTES:
        raise UrdfError(f"larger than {format_bytes(MAX_URDF_BYTES)}: not a robot description")
    reader = _Reader()
    try:
        reader.parse(data)
    except expat.ExpatError as exc:
        message = expat.errors.messages.get(exc.code, str(exc))
        raise UrdfError(f"not XML: {message}", exc.lineno, exc.offset + 1) from None
    if reader.root is None:
        raise UrdfError("not XML: no element")
    root, line, column = reader.root
    if root != "robot":
        raise UrdfError(f"not a URDF: the root element is <{root}>, expected <robot>", line, column)
    urdf = Urdf(path, tuple(reader.links), tuple(reader.joints))
    _check_tree(urdf, reader.link_lines)
    return urdf


class _Reader:
    """Collects the links and joints directly under <robot>, with their lines."""

    def __init__(self) -> None:
        self.root: tuple[str, int, int] | None = None
        self.links: list[str] = []
        self.link_lines: dict[str, int] = {}
        self.joints: list[UrdfJoint] = []
        self._stack: list[str] = []
        self._joint: dict[str, str] | None = None
        self._joint_line = 0
        self._parser = expat.ParserCreate()

    def parse(self, data: bytes) -> None:
        parser = self._parser
        parser.StartElementHandler = self._start
        parser.EndElementHandler = self._end
        parser.EntityDeclHandler = self._entity
        parser.Parse(data, True)

    def _where(self) -> tuple[int, int]:
        return self._parser.CurrentLineNumber, self._parser.CurrentColumnNumber + 1

    def _entity(self, name: str, *_: object) -> None:
        line, column = self._where()
        raise UrdfError(f"declares the XML entity {name!r}: a URDF has none", line, column)

    def _start(self, tag: str, attributes: dict[str, str]) -> None:
        line, column = self._where()
        depth = len(self._stack)
        self._stack.append(tag)
        if depth == 0:
            self.root = (tag, line, column)
        elif depth == 1 and tag == "link":
            name = _required(attributes, "name", "<link>", line, column)
            if name in self.link_lines:
                raise UrdfError(
                    f"a second link named {name!r} (the first is on line {self.link_lines[name]})",
                    line,
                    column,
                )
            self.links.append(name)
            self.link_lines[name] = line
        elif depth == 1 and tag == "joint":
            name = _required(attributes, "name", "<joint>", line, column)
            kind = _required(attributes, "type", f"joint {name!r}", line, column)
            self._joint = {"name": name, "type": kind}
            self._joint_line = line
        elif depth == 2 and self._joint is not None and tag in ("parent", "child"):
            what = f"<{tag}> of joint {self._joint['name']!r}"
            self._joint[tag] = _required(attributes, "link", what, line, column)

    def _end(self, tag: str) -> None:
        self._stack.pop()
        if len(self._stack) == 1 and tag == "joint" and self._joint is not None:
            joint, self._joint = self._joint, None
            for end in ("parent", "child"):
                if end not in joint:
                    raise UrdfError(
                        f"joint {joint['name']!r} has no <{end} link=...>", self._joint_line
                    )
            self.joints.append(
                UrdfJoint(
                    joint["name"], joint["type"], joint["parent"], joint["child"], self._joint_line
                )
            )


def _required(attributes: dict[str, str], name: str, what: str, line: int, column: int) -> str:
    value = attributes.get(name, "")
    if not value:
        raise UrdfError(f"{what} has no {name}=", line, column)
    return value


def _check_tree(urdf: Urdf, link_lines: dict[str, int]) -> None:
    """Joints of supported types between declared links, the links one tree, one arm."""
    if not urdf.links:
        raise UrdfError("not a robot: the URDF declares no <link>")
    seen: dict[str, int] = {}
    parent_of: dict[str, str] = {}
    for joint in urdf.joints:
        if joint.name in seen:
            raise UrdfError(
                f"a second joint named {joint.name!r} (the first is on line {seen[joint.name]})",
                joint.line,
            )
        seen[joint.name] = joint.line
        if joint.type not in (*MOVABLE, "fixed"):
            raise UrdfError(
                f"joint {joint.name!r} is {joint.type}: fcctl's arm model takes revolute, "
                "prismatic and fixed joints",
                joint.line,
            )
        for end in (joint.parent, joint.child):
            if end not in link_lines:
                raise UrdfError(f"joint {joint.name!r} names no declared link {end!r}", joint.line)
        if joint.child in parent_of:
            raise UrdfError(
                f"link {joint.child!r} is the child of two joints "
                f"({parent_of[joint.child]!r} and {joint.name!r}): not a tree",
                joint.line,
            )
        parent_of[joint.child] = joint.name
    roots = [link for link in urdf.links if link not in parent_of]
    if len(roots) != 1:
        detail = f"roots {', '.join(roots)}" if roots else "every link has a parent: a loop"
        raise UrdfError(f"the links are not one tree ({detail})")
    if not urdf.movable:
        raise UrdfError("the URDF has no revolute or prismatic joint: not an arm")
