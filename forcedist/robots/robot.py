"""A legged robot through Pinocchio: legs, contact frames, mass properties.

:class:`Robot` wraps a ``pinocchio.Model`` with a free-flyer base (the vehicle
body of the paper) and the robot's legs: for each leg the chain of actuated
joints from the base to the frame at the end of the chain, and one contact
(a point foot) or several (a sole's corners) on that frame.  Kinematics
(contact positions, Jacobians, joint torques, torque-limit rows, inverse
kinematics) are in :mod:`forcedist.robots.kinematics`.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from forcedist.errors import InputError
from forcedist.model.body import STANDARD_GRAVITY
from forcedist.robots.catalog import LegSpec

log = logging.getLogger(__name__)

#: Effort limits at or above this (URDF "no limit" placeholders such as 1.8e308) are none.
NO_LIMIT = 1e12

_FOOT_WORDS = re.compile(r"foot|sole|toe", re.IGNORECASE)


@dataclass(frozen=True)
class Leg:
    """One leg: its joints and its contacts.

    Attributes
    ----------
    name
        Leg name.
    frame
        Name of the model frame at the end of the leg's chain.
    contacts
        Contact names (the leg name for a point foot).
    frame_ids
        Model frame index of each contact (sole corners are added as frames).
    joints
        Names of the leg's actuated joints, base to foot.
    v_index
        Their indices in the model's velocity vector (and in ``tau``).
    q_index
        Configuration indices of the leg's one-coordinate joints (for joint limits).
    """

    name: str
    frame: str
    contacts: tuple[str, ...]
    frame_ids: tuple[int, ...]
    joints: tuple[str, ...]
    v_index: tuple[int, ...]
    q_index: tuple[int, ...] = ()


def _leaf_tip_frames(model: pin.Model) -> list[str]:
    """The deepest BODY frame of each leaf joint (a joint without children)."""
    has_child = {int(model.parents[j]) for j in range(1, model.njoints)}
    tips = []
    for j in range(2, model.njoints):
        if j in has_child:
            continue
        best, depth = None, -1
        for fid, frame in enumerate(model.frames):
            if frame.parentJoint != j or frame.type != pin.FrameType.BODY:
                continue
            d, k = 0, fid
            while model.frames[k].parentFrame != k and k != 0:
                k, d = model.frames[k].parentFrame, d + 1
            if d > depth:
                best, depth = frame.name, d
        if best is not None:
            tips.append(best)
    return tips


def auto_legs(model: pin.Model) -> tuple[LegSpec, ...]:
    """Legs found automatically: the tips of leaf chains whose frame names say foot/sole/toe.

    The leg name is the frame name without a ``_foot`` suffix, upper case; the order
    is the model's (URDF) order.  Falls back to every leaf tip when no name matches.
    """
    tips = _leaf_tip_frames(model)
    feet = [t for t in tips if _FOOT_WORDS.search(t)] or tips
    if len(feet) < 2:
        raise InputError(f"found {len(feet)} leg tip frame(s) ({feet}); give feet= explicitly")
    names = [re.sub(r"_?(foot|FOOT|Foot)$", "", f).upper() or f for f in feet]
    if len(set(names)) != len(names):
        names = list(feet)
    return tuple(LegSpec(n, f) for n, f in zip(names, feet, strict=True))


class Robot:
    """A legged robot: a Pinocchio model with a free-flyer base and its legs.

    Parameters
    ----------
    name
        Robot name.
    model
        Pinocchio model whose first joint is a free flyer (the body).
    legs
        The legs' specifications, in the robot's contact order.
    reference
        Reference (standing) configuration ``q0``; its base pose is reset to the
        origin with identity orientation.

    Attributes
    ----------
    feet
        Contact names in the robot's order (one per leg for point feet).
    mass
        Total mass (kg).
    inertia
        Composite inertia about the CoM in body axes at ``q0`` (kg m^2).
    com_offset
        CoM in the base frame at ``q0`` (m).
    nominal_contacts
        Contact positions in the base frame at ``q0``, shape (n, 3).
    height
        Height of the base above the lowest nominal contact (m).
    size
        Largest horizontal distance of a nominal contact from their centroid (m).
    torque_limit
        Effort limit per velocity index (N m), ``inf`` where the URDF gives none.
    """

    def __init__(self, name: str, model: pin.Model, legs: tuple[LegSpec, ...],
                 reference: NDArray[np.float64] | None = None) -> None:
        if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
            raise InputError(f"robot {name!r}: the model's first joint must be a free flyer")
        self.name = name
        self.model = model
        # Pinocchio's default is 9.81: use the stance format's standard gravity throughout
        model.gravity = pin.Motion(np.array([0.0, 0.0, -STANDARD_GRAVITY, 0.0, 0.0, 0.0]))
        self.legs = tuple(self._make_leg(spec) for spec in legs)
        self.data = model.createData()
        self.feet = [c for leg in self.legs for c in leg.contacts]
        self._contact_frame = {c: f for leg in self.legs
                               for c, f in zip(leg.contacts, leg.frame_ids, strict=True)}
        self._leg_of = {c: leg for leg in self.legs for c in leg.contacts}
        q0 = pin.neutral(model) if reference is None else np.array(reference, dtype=float)
        q0[:7] = [0, 0, 0, 0, 0, 0, 1]
        self.q0 = q0
        limit = np.array(model.effortLimit, dtype=float)
        limit[~np.isfinite(limit) | (limit >= NO_LIMIT) | (limit <= 0)] = np.inf
        self.torque_limit = limit
        self.mass = float(pin.computeTotalMass(model))
        pin.ccrba(model, self.data, q0, np.zeros(model.nv))
        self.inertia = np.array(self.data.Ig.inertia, dtype=float)
        self.com_offset = np.array(pin.centerOfMass(model, self.data, q0), dtype=float)
        pin.framesForwardKinematics(model, self.data, q0)
        self.nominal_contacts = np.array(
            [self.data.oMf[self._contact_frame[c]].translation for c in self.feet])
        self.height = float(-self.nominal_contacts[:, 2].min())
        xy = self.nominal_contacts[:, :2]
        self.size = float(np.linalg.norm(xy - xy.mean(axis=0), axis=1).max())

    def _make_leg(self, spec: LegSpec) -> Leg:
        model = self.model
        if not model.existFrame(spec.frame):
            raise InputError(f"robot {self.name!r}: no frame {spec.frame!r} for leg {spec.name}")
        fid = model.getFrameId(spec.frame)
        frame = model.frames[fid]
        joints: list[str] = []
        v_index: list[int] = []
        q_index: list[int] = []
        j = frame.parentJoint
        while j > 1:
            joint = model.joints[j]
            if joint.nv > 0:
                joints.append(model.names[j])
                v_index.extend(range(joint.idx_v, joint.idx_v + joint.nv))
                if joint.nq == joint.nv:
                    q_index.extend(range(joint.idx_q, joint.idx_q + joint.nq))
            j = model.parents[j]
        if not joints:
            raise InputError(f"robot {self.name!r}: leg {spec.name} has no actuated joint")
        contacts: tuple[str, ...]
        ids: tuple[int, ...]
        if not spec.corners:
            contacts, ids = (spec.name,), (fid,)
        else:
            contacts = tuple(f"{spec.name}_{suffix}" for suffix, _ in spec.corners)
            ids = tuple(
                model.addFrame(pin.Frame(c, frame.parentJoint, fid,
                                         frame.placement * pin.SE3(np.eye(3), np.array(p)),
                                         pin.FrameType.OP_FRAME))
                for c, (_, p) in zip(contacts, spec.corners, strict=True)
            )
        order = np.argsort(v_index)
        return Leg(spec.name, spec.frame, contacts, ids,
                   tuple(joints[::-1]), tuple(int(v_index[i]) for i in order),
                   tuple(sorted(q_index)))

    # ----- lookups ----------------------------------------------------------
    @property
    def leg_names(self) -> list[str]:
        """Leg names in order."""
        return [leg.name for leg in self.legs]

    def leg(self, name: str) -> Leg:
        """The leg called ``name``, or the leg that owns contact ``name``."""
        for leg in self.legs:
            if leg.name == name:
                return leg
        if name in self._leg_of:
            return self._leg_of[name]
        from forcedist.errors import UnknownNameError

        raise UnknownNameError("leg", name, self.leg_names)

    def contact_frame(self, contact: str) -> int:
        """Model frame index of a contact."""
        if contact not in self._contact_frame:
            from forcedist.errors import UnknownNameError

            raise UnknownNameError("contact", contact, self.feet)
        return self._contact_frame[contact]

    def configuration(self, position: NDArray[np.float64], quaternion_wxyz: NDArray[np.float64],
                      joints: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """A configuration with the base at ``position``/``quaternion_wxyz`` (body to world).

        The leg joints are those of ``q0`` unless ``joints`` (``q[7:]``) is given.
        """
        q = self.q0.copy()
        q[:3] = position
        w, x, y, z = np.asarray(quaternion_wxyz, dtype=float)
        q[3:7] = [x, y, z, w]
        if joints is not None:
            q[7:] = joints
        return q

    def __repr__(self) -> str:
        return (f"Robot({self.name!r}, mass={self.mass:.2f} kg, feet={self.feet}, "
                f"nq={self.model.nq})")


def build_model(urdf: str | Path) -> pin.Model:
    """A Pinocchio model of a URDF with a free-flyer root (no meshes are read)."""
    path = Path(urdf)
    if not path.is_file():
        raise InputError(f"no URDF file at {path}")
    _check_urdf_xml(path)
    with tempfile.TemporaryFile() as printed:
        failure: Exception | None = None
        with _file_descriptor_2(printed):
            try:
                model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
            except (RuntimeError, ValueError) as exn:
                failure = exn
        printed.seek(0)
        lines = printed.read().decode("utf-8", "replace").splitlines()
    said = [line.split("Error:", 1)[1].strip() for line in lines if "Error:" in line]
    if failure is not None:
        detail = f" ({'; '.join(said)})" if said else ""
        raise InputError(f"cannot read URDF {path}: {failure}{detail}") from failure
    for line in lines:
        log.info("urdfdom: %s", line)
    return model


@contextlib.contextmanager
def _file_descriptor_2(file: IO[bytes]) -> Iterator[None]:
    """Send what C++ code prints on file descriptor 2 (urdfdom's errors) to ``file``."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        os.dup2(file.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


#: Largest URDF file read (bytes).
MAX_URDF_BYTES = 64 * 2**20


def _check_urdf_xml(path: Path) -> None:
    """Refuse a file that is not XML with a ``<robot>`` root before Pinocchio reads it.

    urdfdom prints its parse errors straight to the terminal (file descriptor 2),
    around any message of ours: checked here first, a bad file gives one clean line.
    """
    import xml.etree.ElementTree as ET

    try:
        if path.stat().st_size > MAX_URDF_BYTES:
            raise InputError(f"URDF {path} is larger than {MAX_URDF_BYTES} bytes")
        root = ET.parse(path).getroot()
    except ET.ParseError as exn:
        raise InputError(f"cannot read URDF {path}: not XML ({exn})") from exn
    except OSError as exn:
        raise InputError(f"cannot read URDF {path}: {exn.strerror or exn}") from exn
    if root.tag != "robot":
        raise InputError(f"cannot read URDF {path}: its root element is <{root.tag}>, "
                         "not <robot>")
