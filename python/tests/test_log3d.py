"""The logs' 3-D channels (Foxglove's well-known schemas, JSON): read back with Python's
mcap and checked against the simulation's own sole poses and the URDF."""

import json
import pathlib
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import ezr

mcap_reader = pytest.importorskip("mcap.reader")

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _read(path):
    out = {}
    schemas = {}
    with open(path, "rb") as f:
        for schema, channel, message in mcap_reader.make_reader(f).iter_messages():
            schemas[channel.topic] = schema.name
            out.setdefault(channel.topic, []).append((message.log_time, json.loads(message.data)))
    return out, schemas


def _se3(t):
    """One transform as a Pinocchio SE3 (an oracle of its own for the quaternion algebra)."""
    q, p = t["rotation"], t["translation"]
    r = pin.Quaternion(q["w"], q["x"], q["y"], q["z"]).toRotationMatrix()
    return pin.SE3(r, np.array([p["x"], p["y"], p["z"]]))


def _world(tf, frame):
    """`frame`'s world pose composed through the tree of one FrameTransforms message."""
    parent = {t["child_frame_id"]: t for t in tf["transforms"]}
    m = pin.SE3.Identity()
    while frame != "world":
        t = parent[frame]
        m = _se3(t) * m
        frame = t["parent_frame_id"]
    return m


@pytest.fixture(scope="module")
def jump_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "jump.mcap"
    r = ezr.simulate("jump", log=str(path))
    return _read(path), r


def test_the_3d_channels_carry_foxglove_schemas(jump_log):
    (msgs, schemas), r = jump_log
    assert schemas["/tf"] == schemas["/tf/plan"] == "foxglove.FrameTransforms"
    assert schemas["/scene/robot"] == schemas["/scene/markers"] == "foxglove.SceneUpdate"
    n = len(msgs["/ezr/rt/sensors"])
    assert len(msgs["/tf"]) == len(msgs["/tf/plan"]) == len(msgs["/scene/markers"]) == n
    # The geometry once a second, from the first tick.
    assert len(msgs["/scene/robot"]) == (n + 999) // 1000
    assert msgs["/scene/robot"][0][0] == msgs["/tf"][0][0]


def test_each_sole_frame_is_where_the_simulation_put_the_sole_at_every_tick(jump_log):
    """The measured tree (our forward kinematics of the frame's base pose and joint angles)
    against the physics engine's own sole poses, at the frame's time."""
    (msgs, _), _ = jump_log
    truth = {round(m["t"] * 1e9): m for _, m in msgs["/ezr/truth"]}
    checked = 0
    for (_, tf), (_, frame) in zip(msgs["/tf"], msgs["/ezr/rt/sensors"]):
        t = truth.get(frame["stamp_ns"])
        if t is None:
            continue  # the first frame: the state before any step
        for leg, name in enumerate(["left_sole", "right_sole"]):
            p = _world(tf, name).translation
            assert np.abs(p - t["soles"][leg]).max() < 1e-9, (frame["stamp_ns"], name, p, t["soles"][leg])
        checked += 1
    assert checked >= len(msgs["/tf"]) - 1


def test_every_urdf_link_has_a_frame_in_both_trees_and_its_geometry(jump_log):
    (msgs, _), _ = jump_log
    urdf = ET.parse(ROOT / "robots" / "ezr_biped.urdf").getroot()
    links = [l.get("name") for l in urdf.findall("link")]
    tf = msgs["/tf"][0][1]
    plan = msgs["/tf/plan"][0][1]
    frames = {t["child_frame_id"] for t in tf["transforms"]}
    planned = {t["child_frame_id"] for t in plan["transforms"]}
    for name in links:
        assert name in frames and "plan/" + name in planned, name
    assert {"left_sole", "right_sole"} <= frames
    # Each link's boxes as the URDF gives them, in the link's frame.
    scene = msgs["/scene/robot"][0][1]
    by_frame = {e["frame_id"]: e for e in scene["entities"]}
    boxes = 0
    for link in urdf.findall("link"):
        for v in link.findall("visual"):
            size = [float(x) for x in v.find("geometry/box").get("size").split()]
            xyz = [float(x) for x in v.find("origin").get("xyz").split()]
            for frame in [link.get("name"), "plan/" + link.get("name")]:
                cube = by_frame[frame]["cubes"][0]
                got = [cube["size"][k] for k in "xyz"]
                assert np.allclose(got, size, atol=1e-12), (frame, got, size)
                pos = [cube["pose"]["position"][k] for k in "xyz"]
                assert np.allclose(pos, xyz, atol=1e-12), (frame, pos, xyz)
                boxes += 1
    assert boxes == 2 * len(links)
    # The soles as thin boxes of the role file's size.
    sole = by_frame["left_sole"]["cubes"][0]["size"]
    assert (sole["x"], sole["y"]) == (0.22, 0.12)


def test_the_markers_show_the_plan_and_the_measurement(jump_log):
    (msgs, _), r = jump_log
    k = 300  # standing on the right foot, loaded
    plan = msgs["/ezr/rt/plan"][k][1]
    truth = msgs["/ezr/truth"][k][1]
    e = msgs["/scene/markers"][k][1]["entities"][0]
    assert e["frame_id"] == "world"
    centres = [[s["pose"]["position"][a] for a in "xyz"] for s in e["spheres"]]
    assert np.allclose(centres[0], plan["com_ref"], atol=1e-12)
    assert np.allclose(centres[1], truth["com"], atol=1e-12)
    assert np.allclose(centres[-1][:2], truth["zmp"], atol=1e-12)
    assert "support (right)" in e["texts"][0]["text"]
    # The loaded foot's force, as long as the force (1 m per kN) and pointing up.
    (arrow,) = e["arrows"]
    length = arrow["shaft_length"] + arrow["head_length"]
    assert length == pytest.approx(sum(truth["grf_z"]) * 1e-3, rel=0.02)
    assert arrow["pose"]["position"]["z"] == pytest.approx(0.0, abs=2e-3)


def test_the_shipped_foxglove_layout_shows_channels_the_log_has(jump_log):
    """foxglove/ezr-layout.json: a 3-D panel on the log's scene topics and plots whose
    message paths (topic.field[index]) exist in a simulation log, with numbers there."""
    (msgs, _), _ = jump_log
    layout = json.loads((ROOT / "foxglove" / "ezr-layout.json").read_text())
    panels = layout["configById"]
    three_d = [v for k, v in panels.items() if k.startswith("3D!")]
    assert len(three_d) == 1
    for topic in three_d[0]["topics"]:
        assert topic in msgs, topic
    plots = [v for k, v in panels.items() if k.startswith("Plot!")]
    assert len(plots) == 3
    for plot in plots:
        for path in plot["paths"]:
            topic, field = path["value"].split(".", 1)
            name, _, index = field.partition("[")
            assert topic in msgs, topic
            values = [m[name] for _, m in msgs[topic] if m.get(name) is not None]
            assert values, path["value"]
            if index:
                values = [v[int(index.rstrip("]"))] for v in values]
            assert all(isinstance(v, (int, float)) for v in values), path["value"]
    # Every panel the layout tree names is configured.
    def leaves(node):
        if isinstance(node, str):
            return [node]
        return leaves(node["first"]) + leaves(node["second"])
    assert sorted(leaves(layout["layout"])) == sorted(panels)
