"""A MuJoCo scene for eye-in-hand visual servoing with the Panda.

The arm is generated from the project's bundled URDF (``vservo.bundled_urdf("panda")``):
each URDF joint of the chain ``panda_link0 -> panda_hand_tcp`` becomes a MuJoCo body
with the joint's origin, axis, limits and the link's inertia, so the engine's kinematics
and the controller's (``vservo.Robot("panda")``) are the same model; the meshes are
replaced by capsules between joint origins (visual only, no contacts). A camera sits on
the tool centre point at ``e_m_c``. The target is four dark dots on a light table, placed
so that the camera sees it centred at ``DESIRED_DEPTH`` when the arm is at ``Q_STAR``.
A light plate (a mocap body) crosses the line of sight for a few seconds.

Velocity commands go through ``intvelocity`` actuators (the command is integrated into a
position reference, tracked by a stiff servo): the engine steps ``substeps`` times per
control period, so the joint velocity is tracked with lag and overshoot, as on a real arm.

Conventions: our camera frame has z forward, x right, y down; a MuJoCo camera looks along
its -z with y up, so the MuJoCo camera is our frame turned by pi about x.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

import vservo

#: The Panda's "ready" configuration: the hand points straight down.
Q_STAR = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])
#: Camera to target distance at the desired pose, metres.
DESIRED_DEPTH = 0.5
#: The target: a 10 cm square (the paper's), in its frame (z into the table).
O_POINTS = np.array(
    [[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]]
)
BASE_LINK, TIP_LINK = "panda_link0", "panda_hand_tcp"

# The camera's pi turn about x, between our convention and MuJoCo's.
_FLIP = np.diag([1.0, -1.0, -1.0])


def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF's roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_quat(m: np.ndarray) -> np.ndarray:
    """A rotation matrix as a unit quaternion (w, x, y, z), MuJoCo's order."""
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(m, dtype=float).reshape(9))
    return q


def _vec(text: str | None, default: str = "0 0 0") -> np.ndarray:
    return np.array([float(v) for v in (text or default).split()])


def _fmt(v) -> str:
    return " ".join(repr(float(x)) for x in np.ravel(v))


@dataclass
class UrdfJoint:
    """One URDF joint of the chain."""

    name: str
    kind: str
    parent: str
    child: str
    xyz: np.ndarray
    rpy: np.ndarray
    axis: np.ndarray
    limits: tuple[float, float] | None


def urdf_chain(urdf_text: str, base: str = BASE_LINK, tip: str = TIP_LINK):
    """The joints from ``base`` to ``tip`` and the inertials of their links."""
    root = ET.fromstring(urdf_text)
    joints = {}
    for j in root.findall("joint"):
        origin = j.find("origin")
        axis = j.find("axis")
        limit = j.find("limit")
        lim = None
        if limit is not None and limit.get("lower") is not None and j.get("type") != "continuous":
            lim = (float(limit.get("lower")), float(limit.get("upper")))
        jt = UrdfJoint(
            name=j.get("name"),
            kind=j.get("type"),
            parent=j.find("parent").get("link"),
            child=j.find("child").get("link"),
            xyz=_vec(origin.get("xyz") if origin is not None else None),
            rpy=_vec(origin.get("rpy") if origin is not None else None),
            axis=_vec(axis.get("xyz") if axis is not None else None, "1 0 0"),
            limits=lim,
        )
        joints[jt.child] = jt
    chain = []
    link = tip
    while link != base:
        if link not in joints:
            raise ValueError(f"URDF: no joint leads to link {link!r} from {base!r}")
        chain.append(joints[link])
        link = joints[link].parent
    chain.reverse()
    inertials = {}
    for l in root.findall("link"):
        i = l.find("inertial")
        if i is None:
            continue
        o = i.find("origin")
        t = i.find("inertia")
        inertials[l.get("name")] = dict(
            xyz=_vec(o.get("xyz") if o is not None else None),
            rpy=_vec(o.get("rpy") if o is not None else None),
            mass=float(i.find("mass").get("value")),
            inertia=[float(t.get(k)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")],
        )
    return chain, inertials


@dataclass
class SceneConfig:
    """What the scene is made of."""

    width: int = 160
    height: int = 120
    focal_px: float = 200.0
    #: the camera in the tool-centre-point frame (t, theta u)
    e_m_c: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    dot_radius: float = 0.009
    #: physics step, s, and steps per control period
    timestep: float = 0.002
    substeps: int = 20
    #: intvelocity servo: stiffness (N m / rad) and joint damping (N m s / rad)
    kp: float = 600.0
    damping: float = 30.0
    armature: float = 0.1
    #: the occluding plate: half sizes (m), fraction of the camera-target line
    #: where it flies, sweep start/end (s) and half-amplitude (m)
    plate: tuple = (0.04, 0.06, 0.003)
    plate_fraction: float = 0.5
    occlusion: tuple = (1.0, 4.0)
    sweep: float = 0.16
    q_star: np.ndarray = field(default_factory=lambda: Q_STAR.copy())

    @property
    def period(self) -> float:
        return self.timestep * self.substeps

    def camera(self) -> vservo.Camera:
        return vservo.Camera(
            self.focal_px, self.focal_px, self.width / 2, self.height / 2, self.width, self.height
        )


def target_pose(config: SceneConfig) -> np.ndarray:
    """``bMo``: the target centred at ``DESIRED_DEPTH`` on the optical axis of the camera
    at ``q_star``, its axes those of that camera (z into the table)."""
    rig = vservo.EyeInHand(vservo.Robot("panda"), np.array(config.e_m_c))
    b_m_c = rig.b_m_c(config.q_star)
    c_m_o = np.eye(4)
    c_m_o[2, 3] = DESIRED_DEPTH
    return b_m_c @ c_m_o


def build_mjcf(config: SceneConfig) -> str:
    """The MJCF text of the scene."""
    chain, inertials = urdf_chain(vservo.bundled_urdf("panda"))
    b_m_o = target_pose(config)
    if abs(b_m_o[2, 2] + 1.0) > 1e-9:
        raise ValueError("the camera at q_star does not look straight down: the table would tilt")
    table_z = b_m_o[2, 3]
    fovy = math.degrees(2.0 * math.atan(config.height / 2.0 / config.focal_px))

    root = ET.Element("mujoco", model="panda_visual_servo")
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    ET.SubElement(root, "option", timestep=repr(config.timestep), integrator="implicitfast")
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "headlight", ambient="0.5 0.5 0.5", diffuse="0.4 0.4 0.4", specular="0 0 0")
    ET.SubElement(visual, "quality", offsamples="4")
    ET.SubElement(visual, "global", offwidth=str(max(config.width, 64)), offheight=str(max(config.height, 64)))
    asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "material", name="table", rgba="0.85 0.85 0.82 1", emission="0.3", specular="0")
    ET.SubElement(asset, "material", name="dot", rgba="0.02 0.02 0.02 1", specular="0")
    ET.SubElement(asset, "material", name="plate", rgba="0.95 0.95 0.95 1", emission="0.6", specular="0")
    ET.SubElement(asset, "material", name="arm", rgba="0.9 0.9 0.9 1")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "joint", damping=repr(config.damping), armature=repr(config.armature))
    ET.SubElement(default, "geom", contype="0", conaffinity="0")

    world = ET.SubElement(root, "worldbody")
    # the table: its top at the target's height, centred under the target
    cx, cy = b_m_o[0, 3], b_m_o[1, 3]
    ET.SubElement(
        world, "geom", name="table", type="box", material="table",
        pos=_fmt([cx, cy, table_z - 0.02]), size="3 3 0.02",
    )
    target = ET.SubElement(world, "body", name="target", pos=_fmt(b_m_o[:3, 3]), quat=_fmt(matrix_quat(b_m_o[:3, :3])))
    for i, p in enumerate(O_POINTS):
        # disks lying on the table (-z of the target frame is up)
        ET.SubElement(
            target, "geom", name=f"dot{i}", type="cylinder", material="dot",
            pos=_fmt([p[0], p[1], -0.0006]), size=_fmt([config.dot_radius, 0.0005]),
        )
        ET.SubElement(target, "site", name=f"dot{i}", pos=_fmt(p), size="0.001")
    plate = ET.SubElement(world, "body", name="plate", mocap="true", pos="0 0 -5")
    ET.SubElement(plate, "geom", type="box", material="plate", size=_fmt(config.plate))

    # the arm, body by body along the URDF chain
    parent = ET.SubElement(world, "body", name=BASE_LINK, gravcomp="1")
    _inertial(parent, inertials.get(BASE_LINK))
    bodies = {BASE_LINK: parent}
    actuated = []
    for j in chain:
        body = ET.SubElement(
            bodies[j.parent], "body", name=j.child, gravcomp="1",
            pos=_fmt(j.xyz), quat=_fmt(matrix_quat(rpy_matrix(*j.rpy))),
        )
        bodies[j.child] = body
        _inertial(body, inertials.get(j.child))
        if j.kind in ("revolute", "continuous", "prismatic"):
            attrs = dict(name=j.name, type="slide" if j.kind == "prismatic" else "hinge", axis=_fmt(j.axis))
            if j.limits is not None:
                attrs["range"] = _fmt(j.limits)
            ET.SubElement(body, "joint", **attrs)
            actuated.append(j)
        elif j.kind != "fixed":
            raise ValueError(f"URDF joint {j.name}: type {j.kind} not supported")
        # a capsule from the parent's origin to this joint's origin
        if np.linalg.norm(j.xyz) > 1e-3:
            ET.SubElement(
                bodies[j.parent], "geom", type="capsule", material="arm", size="0.035", group="1",
                fromto=_fmt(np.concatenate([np.zeros(3), j.xyz])),
            )
    tcp = bodies[TIP_LINK]
    e_m_c = vservo.pose_matrix(np.array(config.e_m_c))
    cam_body = ET.SubElement(tcp, "body", name="camera", pos=_fmt(e_m_c[:3, 3]), quat=_fmt(matrix_quat(e_m_c[:3, :3])))
    ET.SubElement(cam_body, "camera", name="hand", quat="0 1 0 0", fovy=repr(fovy))

    act = ET.SubElement(root, "actuator")
    for j in actuated:
        attrs = dict(name=j.name, joint=j.name, kp=repr(config.kp))
        if j.limits is not None:
            attrs["actrange"] = _fmt(j.limits)
        ET.SubElement(act, "intvelocity", **attrs)
    return ET.tostring(root, encoding="unicode")


def _inertial(body: ET.Element, inertial: dict | None) -> None:
    """The link's inertial: the URDF's tensor, turned by its rpy into the body axes
    (MJCF's fullinertia is given in the body frame, without a rotation)."""
    if inertial is None:
        return
    ixx, iyy, izz, ixy, ixz, iyz = inertial["inertia"]
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    r = rpy_matrix(*inertial["rpy"])
    t = r @ tensor @ r.T
    if inertial["mass"] <= 0.0 or np.linalg.eigvalsh(t).min() <= 0.0:
        # a massless frame (a fixed joint's link): no inertial, MuJoCo merges nothing
        return
    ET.SubElement(
        body, "inertial", pos=_fmt(inertial["xyz"]), mass=repr(inertial["mass"]),
        fullinertia=_fmt([t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2]]),
    )


class Scene:
    """The MuJoCo model and data of the scene, its renderer and ground truth."""

    def __init__(self, config: SceneConfig | None = None):
        import mujoco

        self.mj = mujoco
        self.config = config or SceneConfig()
        self.xml = build_mjcf(self.config)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self.joint_ids = [self.model.joint(f"panda_joint{i}").id for i in range(1, 8)]
        self.qpos_adr = np.array([self.model.jnt_qposadr[j] for j in self.joint_ids])
        self.dof_adr = np.array([self.model.jnt_dofadr[j] for j in self.joint_ids])
        self.cam_id = self.model.camera("hand").id
        self.base_id = self.model.body(BASE_LINK).id
        self.tip_id = self.model.body(TIP_LINK).id
        self.plate_mocap = self.model.body_mocapid[self.model.body("plate").id]
        self.b_m_o = target_pose(self.config)
        self._renderer = None
        # the hand camera does not draw the arm's own capsules (geom group 1): they
        # stand in for the meshes and would be seen where the real links are not
        self.scene_option = mujoco.MjvOption()
        self.scene_option.geomgroup[1] = 0

    @property
    def renderer(self):
        if self._renderer is None:
            self._renderer = self.mj.Renderer(self.model, self.config.height, self.config.width)
        return self._renderer

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def reset(self, q0: np.ndarray) -> None:
        """The arm at rest at ``q0``, the actuators' references at ``q0``."""
        self.mj.mj_resetData(self.model, self.data)
        self.data.qpos[self.qpos_adr] = q0
        self.data.act[:] = q0
        self.data.ctrl[:] = 0.0
        self.mj.mj_forward(self.model, self.data)

    def q(self) -> np.ndarray:
        """The encoders: joint positions."""
        return self.data.qpos[self.qpos_adr].copy()

    def step(self, q_dot: np.ndarray) -> None:
        """Commands the joint velocity for one control period (``substeps`` physics steps)."""
        self.data.ctrl[:] = q_dot
        for _ in range(self.config.substeps):
            self.mj.mj_step(self.model, self.data)

    def body_pose(self, body_id: int) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = self.data.xmat[body_id].reshape(3, 3)
        m[:3, 3] = self.data.xpos[body_id]
        return m

    def tip_pose(self) -> np.ndarray:
        """``bMe`` from the engine: the tool centre point in the base body's frame."""
        return np.linalg.inv(self.body_pose(self.base_id)) @ self.body_pose(self.tip_id)

    def w_m_c(self) -> np.ndarray:
        """The camera in the world, our convention (z forward, y down), from the engine."""
        m = np.eye(4)
        m[:3, :3] = self.data.cam_xmat[self.cam_id].reshape(3, 3) @ _FLIP
        m[:3, 3] = self.data.cam_xpos[self.cam_id]
        return m

    def c_m_o(self) -> np.ndarray:
        """The true target pose in the camera."""
        return np.linalg.inv(self.w_m_c()) @ self.b_m_o

    def place_plate(self, t: float) -> bool:
        """Flies the plate across the line of sight during the occlusion window: at
        ``plate_fraction`` of the way from the camera to the target, sweeping along the
        camera's x axis. Returns whether it is in the scene."""
        t0, t1 = self.config.occlusion
        if not (t0 <= t <= t1):
            self.data.mocap_pos[self.plate_mocap] = [0.0, 0.0, -5.0]
            return False
        w_m_c = self.w_m_c()
        cam, centre = w_m_c[:3, 3], self.b_m_o[:3, 3]
        on_line = cam + self.config.plate_fraction * (centre - cam)
        phase = (t - t0) / (t1 - t0)
        offset = (2.0 * phase - 1.0) * self.config.sweep
        self.data.mocap_pos[self.plate_mocap] = on_line + offset * w_m_c[:3, 0]
        self.data.mocap_quat[self.plate_mocap] = matrix_quat(w_m_c[:3, :3])
        return True

    def render(self) -> np.ndarray:
        """The hand camera's image, (H, W, 3) uint8 RGB (row 0 at the top)."""
        self.mj.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.cam_id, scene_option=self.scene_option)
        return self.renderer.render()
