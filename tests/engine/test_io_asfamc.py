"""ASF/AMC (CMU skeleton + motion) reader: bone positions as the Acclaim formula gives them,
a BVH round trip with the same world positions, and malformed AMCs refused naming the line.
Every file is written here (a CMU-shaped 6-bone leg-and-spine with tilted bone axes)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import io as mio
from motionlab.io.asfamc import parse_asf_amc
from motionlab.kinematics import motion_world_positions

#: name, parent, direction, length, axis (deg, XYZ), dofs
BONES = [
    ("lhipjoint", "root", (0.69, -0.65, 0.32), 2.4, (0, 0, -20), ()),
    ("lfemur", "lhipjoint", (0.34, -0.94, 0.0), 7.1, (0, 0, 20), ("rx", "ry", "rz")),
    ("ltibia", "lfemur", (0.34, -0.94, 0.0), 7.4, (10, 0, 20), ("rx",)),
    ("lowerback", "root", (0.01, 0.99, -0.1), 2.0, (0, 0, 0), ("rx", "ry", "rz")),
    ("upperback", "lowerback", (0.0, 1.0, 0.01), 2.1, (5, -3, 0), ("rx", "ry", "rz")),
    ("head", "upperback", (0.0, 1.0, 0.0), 1.5, (0, 0, 0), ("ry", "rx")),
]
LENGTH_UNIT = 0.45


def asf_text() -> str:
    """SYNTHETIC: an ASF in CMU's layout."""
    out = [
        "# synthetic skeleton", ":version 1.10", ":name VICON", ":units", "  mass 1.0",
        f"  length {LENGTH_UNIT}", "  angle deg", ":documentation", "  made by the tests",
        ":root", "   order TX TY TZ RX RY RZ", "   axis XYZ", "   position 0 0 0",
        "   orientation 0 0 0", ":bonedata",
    ]  # fmt: skip
    for k, (name, _, direction, length, axis, dofs) in enumerate(BONES, start=1):
        out += ["  begin", f"     id {k}", f"     name {name}"]
        out += [f"     direction {' '.join(map(str, direction))}", f"     length {length}"]
        out += [f"     axis {' '.join(map(str, axis))}  XYZ"]
        if dofs:
            out += [f"    dof {' '.join(dofs)}", "    limits (-160.0 20.0)"]
            out += ["            (-70.0 70.0)"] * (len(dofs) - 1)
        out += ["  end"]
    out += [":hierarchy", "  begin", "    root lhipjoint lowerback", "    lhipjoint lfemur"]
    out += ["    lfemur ltibia", "    lowerback upperback", "    upperback head", "  end"]
    return "\n".join(out) + "\n"


def motion_values(frames: int = 15, seed: int = 2) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, frames)[:, None]
    out = {
        "root": np.hstack(
            [rng.normal(0, 5, (1, 3)) + 10 * t, 30 * np.sin(3 * t + rng.normal(0, 1, (1, 3)))]
        )
    }
    for name, *_, dofs in BONES:
        if dofs:
            out[name] = 40 * np.sin(2 * t + rng.normal(0, 1, (1, len(dofs))))
    return {name: np.round(v, 6) for name, v in out.items()}  # as amc_text writes them


def amc_text(values: dict[str, np.ndarray]) -> str:
    """SYNTHETIC: an AMC in CMU's layout (frames from 1, fully specified, degrees)."""
    out = ["#!OML:ASF synthetic.asf", ":FULLY-SPECIFIED", ":DEGREES"]
    for t in range(values["root"].shape[0]):
        out.append(str(t + 1))
        for name, v in values.items():
            out.append(name + " " + " ".join(f"{x:.6f}" for x in v[t]))
    return "\n".join(out) + "\n"


def _matrix(angles_deg, order) -> np.ndarray:
    """Rotations about the axes of ``order`` applied in turn, as 3x3 matrices (column vectors)."""
    out = np.eye(3)
    for a, axis in zip(np.deg2rad(angles_deg), order, strict=True):
        c, s = np.cos(a), np.sin(a)
        r = {
            "x": [[1, 0, 0], [0, c, -s], [0, s, c]],
            "y": [[c, 0, s], [0, 1, 0], [-s, 0, c]],
            "z": [[c, -s, 0], [s, c, 0], [0, 0, 1]],
        }[axis[-1]]
        out = np.array(r) @ out
    return out


def acclaim_bone_ends(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The Acclaim formula written out with matrices: an independent check of the reader."""
    T = values["root"].shape[0]
    ends: dict[str, np.ndarray] = {"root": values["root"][:, :3] / LENGTH_UNIT}
    world: dict[str, list[np.ndarray]] = {
        "root": [_matrix(values["root"][t, 3:], "xyz") for t in range(T)]
    }
    for name, parent, direction, length, axis, dofs in BONES:
        c = _matrix(axis, "xyz")
        mats, pts = [], []
        for t in range(T):
            m = _matrix(values[name][t], dofs) if dofs else np.eye(3)
            w = world[parent][t] @ c @ m @ c.T
            mats.append(w)
            pts.append(ends[parent][t] + w @ (np.array(direction) * length / LENGTH_UNIT))
        world[name], ends[name] = mats, np.array(pts)
    return ends


def test_bone_ends_are_the_acclaim_formulas() -> None:
    values = motion_values()
    motion = parse_asf_amc(asf_text().encode(), amc_text(values).encode(), fps=120)
    assert motion.n_frames == 15 and motion.fps == pytest.approx(120)
    names = motion.skeleton.names
    assert names == ("root", *(b[0] for b in BONES))
    expected = acclaim_bone_ends(values)
    world = motion_world_positions(motion, include_end_sites=True)
    # Joint j sits at the start of bone j (its parent's end); the End Sites end the leaves.
    for name, parent, *_ in BONES:
        assert_allclose(world[:, names.index(name)], expected[parent], atol=1e-9)
    leaves = [names[j] for j in motion.skeleton.end_site_parents]
    assert leaves == ["ltibia", "head"]
    for k, leaf in enumerate(leaves):
        assert_allclose(world[:, len(names) + k], expected[leaf], atol=1e-9)


def test_it_exports_to_bvh_and_reimports_with_the_same_world_positions() -> None:
    motion = parse_asf_amc(asf_text().encode(), amc_text(motion_values()).encode())
    again = mio.read_bvh(mio.write_bvh(motion))
    before = motion_world_positions(motion, include_end_sites=True)
    after = motion_world_positions(again, include_end_sites=True)
    height = np.ptp(before[..., 1], axis=1).max()
    assert np.abs(after - before).max() <= 1e-6 * height


def test_radians_in_the_amc_are_read_as_radians() -> None:
    values = motion_values()
    radians = {k: v.copy() for k, v in values.items()}
    for k, v in radians.items():
        v[:, 3 if k == "root" else 0 :] = np.deg2rad(v[:, 3 if k == "root" else 0 :])
    text = amc_text(radians).replace(":DEGREES", ":RADIANS")
    a = parse_asf_amc(asf_text().encode(), amc_text(values).encode())
    b = parse_asf_amc(asf_text().encode(), text.encode())
    assert_allclose(motion_world_positions(a), motion_world_positions(b), atol=1e-4)


@pytest.mark.parametrize(
    ("break_it", "message"),
    [
        (lambda ls: ls.insert(5, "lradius 1 2 3"), "line 6: 'lradius' is not a bone of the ASF"),
        (lambda ls: ls.__setitem__(6, ls[6] + " 4.0"), "line 7: ltibia has 2 values but the ASF"),
        (lambda ls: ls.__setitem__(10, "5"), "line 11: frame 5 follows frame 1"),
        (lambda ls: ls.pop(6), "line 4: frame 1 gives no values for ltibia"),
        (lambda ls: ls.__setitem__(4, "root 1 2 x 4 5 6"), "line 5: "),
    ],
    ids=["undeclared bone", "undeclared dof", "frame order", "missing bone", "not a number"],
)
def test_a_malformed_amc_is_refused_naming_the_line(break_it, message) -> None:
    lines = amc_text(motion_values()).split("\n")
    break_it(lines)
    with pytest.raises(ValueError, match=f"walk.amc {message}"):
        parse_asf_amc(asf_text().encode(), "\n".join(lines).encode(), amc_name="walk.amc")


def test_an_asf_whose_hierarchy_names_an_unknown_bone_is_refused() -> None:
    text = asf_text().replace("lfemur ltibia", "lfemur ltibia lfoot")
    with pytest.raises(ValueError, match="'lfoot' is not a bone of this ASF"):
        parse_asf_amc(text.encode(), amc_text(motion_values()).encode())
