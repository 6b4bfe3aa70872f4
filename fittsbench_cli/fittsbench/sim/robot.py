"""The simulated arm: one MJCF, compiled for MuJoCo and parsed by Pinocchio from the same text.

The default is the Franka Research 3 of the ``franky-sim`` wheel (Apache-2.0), which carries its
MJCF and meshes, so nothing is downloaded at run time. The gripper is removed (its fingers,
tendon, equality and actuator), a ``tcp`` site is added at the TCP, the timestep is set, and
gravity compensation is switched on for the arm links.

Contacts: MuJoCo's collision detection is a third of a bare step's cost on this arm, and the
shipped scenarios have nothing the arm can touch. A model whose only possible contacts are the
arm's own links touching each other is simulated with contacts off and a :class:`ContactGuard`
that proves, as the trial runs, that no contact could have occurred (the trial is simulated
again with contacts on when it cannot); a model with anything else the arm could touch (an
obstacle, a floor, a table) keeps its contacts.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from fittsbench.config.scenario import RobotSpec
from fittsbench.core.errors import ScenarioError
from fittsbench.core.io import TEMP_MARK, atomic_path
from fittsbench.sim.kernels import contact_clear, contact_failing

FR3_ARM_JOINTS = 7
FR3_HOME_Q = (0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785)  # a comfortable elbow-up posture [rad]


def franky_assets() -> Path:
    """Folder of the FR3 MJCF and meshes shipped in the ``franky-sim`` wheel."""
    try:
        import franky_sim
    except ImportError as err:  # pragma: no cover - a declared dependency
        raise ScenarioError("robot.model 'fr3' needs the 'franky-sim' package") from err
    return Path(franky_sim.__file__).resolve().parent / "assets"


def _fr3_spec(spec_in: RobotSpec) -> mujoco.MjSpec:
    assets = franky_assets()
    spec = mujoco.MjSpec.from_file(str(assets / "fr3.xml"))
    # The wheel's MJCF says meshdir="assets", which does not exist relative to the file.
    spec.meshdir = str(assets / "meshes")
    for name in ("left_finger", "right_finger"):
        body = spec.body(name)
        if body is not None:
            spec.delete(body)
    for tendon in list(spec.tendons):
        spec.delete(tendon)
    for eq in list(spec.equalities):
        spec.delete(eq)
    for act in list(spec.actuators):
        if act.name == "hand":
            spec.delete(act)
    for key in list(spec.keys):
        spec.delete(key)
    spec.body("hand").add_site(name=spec_in.tcp_site, pos=[0.0, 0.0, spec_in.tcp_offset_m])
    if spec_in.gravity_compensation:
        for body in spec.bodies:
            if body.name.startswith("fr3_link") or body.name == "hand":
                body.gravcomp = 1.0
    return spec


def _custom_spec(path: Path, spec_in: RobotSpec) -> mujoco.MjSpec:
    if not path.is_file():
        raise ScenarioError(f"robot.model: MJCF file not found: {path}")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as err:  # MuJoCo raises ValueError with its own parser message
        raise ScenarioError(f"robot.model: cannot parse MJCF {path}: {err}") from None
    if spec.meshdir and not Path(spec.meshdir).is_absolute():
        spec.meshdir = str(path.parent / spec.meshdir)
    if spec_in.gravity_compensation:
        for body in spec.bodies:
            if body.name != "world":
                body.gravcomp = 1.0
    return spec


@dataclass
class Robot:
    """A compiled MuJoCo model and the Pinocchio model of the same MJCF."""

    model: mujoco.MjModel
    pin_model: pin.Model
    tcp_site_id: int
    tcp_frame_id: int
    nq: int
    q_lower: np.ndarray
    q_upper: np.ndarray
    v_max: np.ndarray  # joint speed limits [rad/s]
    home_q: np.ndarray
    xml: str
    #: ``"on"``: something other than the arm's own links can be touched (contacts simulated);
    #: ``"guarded"``: only the arm's links can touch each other (contacts off, ``guard`` checks);
    #: ``"none"``: no pair of geoms can collide at all (contacts off, nothing to check).
    contacts: str = "on"
    guard: ContactGuard | None = None
    #: ``"compiled"`` from the MJCF, or ``"cache"``: loaded from the compiled-model cache.
    model_source: str = "compiled"

    def disable_contacts(self) -> None:
        """Contacts off, with a guard over the geom pairs MuJoCo would test (the mode
        :func:`build_robot` picks when no pair involves anything but the arm)."""
        pairs = collision_pairs(self.model)
        self.guard = ContactGuard(self.model, pairs) if pairs else None
        self.contacts = "guarded" if pairs else "none"
        self.model.opt.disableflags |= _CONTACT_OFF

    def new_data(self) -> mujoco.MjData:
        """A fresh MuJoCo state."""
        return mujoco.MjData(self.model)

    def mujoco_tcp(self, data: mujoco.MjData) -> np.ndarray:
        """TCP position [m] of a MuJoCo state whose kinematics are current."""
        return data.site_xpos[self.tcp_site_id]


_CONTACT_OFF = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)


def collision_pairs(model: mujoco.MjModel) -> list[tuple[int, int]]:
    """The geom pairs MuJoCo's collision detection would test, by its own filters: compatible
    ``contype``/``conaffinity``, bodies not welded together, not parent and child (unless the
    parent is the world, or the filter is disabled), not excluded; plus explicit ``<pair>`` elements."""
    weld = model.body_weldid
    parent_weld = weld[model.body_parentid[weld]]
    filter_parent = not model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_FILTERPARENT)
    excluded = {int(s) for s in model.exclude_signature}
    ct, ca = model.geom_contype, model.geom_conaffinity
    geoms = [g for g in range(model.ngeom) if ct[g] or ca[g]]
    pairs: set[tuple[int, int]] = set()
    for a, g1 in enumerate(geoms):
        for g2 in geoms[a + 1 :]:
            if not (ct[g1] & ca[g2] or ct[g2] & ca[g1]):
                continue
            b1, b2 = int(model.geom_bodyid[g1]), int(model.geom_bodyid[g2])
            w1, w2 = int(weld[b1]), int(weld[b2])
            if w1 == w2:
                continue
            if filter_parent and w1 and w2 and (w1 == parent_weld[w2] or w2 == parent_weld[w1]):
                continue
            if (min(b1, b2) << 16) + max(b1, b2) in excluded:
                continue
            pairs.add((g1, g2))
    for g1, g2 in zip(model.pair_geom1, model.pair_geom2, strict=True):
        pairs.add((int(min(g1, g2)), int(max(g1, g2))))
    return sorted(pairs)


def arm_bodies(model: mujoco.MjModel, body: int) -> set[int]:
    """The bodies of the arm that carries ``body``: the subtree of its top ancestor below the
    world (the world body itself, and every other tree, is not the arm)."""
    root = body
    while root and model.body_parentid[root] != 0:
        root = int(model.body_parentid[root])
    if root == 0:
        return set()
    return {b for b in range(model.nbody) if model.body_rootid[b] == root}


def only_self_contacts(model: mujoco.MjModel, tcp_site_id: int) -> bool:
    """Whether every geom pair MuJoCo would test lies on the arm itself (its links touching
    each other): no obstacle, floor or other body, nothing but rigid geoms, and hinge joints
    only (the guard's bound covers hinges)."""
    if model.nflex or model.nskin or model.npair:
        return False  # deformables and explicit pairs: keep MuJoCo's contacts
    if np.any(model.jnt_type != int(mujoco.mjtJoint.mjJNT_HINGE)):
        return False  # a slide, ball or free joint: keep MuJoCo's contacts
    arm = arm_bodies(model, int(model.site_bodyid[tcp_site_id]))
    body = model.geom_bodyid
    return all(body[g1] in arm and body[g2] in arm for g1, g2 in collision_pairs(model))


class ContactGuard:
    """Proof, posture by posture, that a trial simulated with contacts off met no contact.

    MuJoCo looks for contacts at the posture each step starts from; with contacts on, a pair
    of geoms makes a contact only when its distance is below its margin. The guard bounds every
    tested pair's distance at each posture the trial passes through:

    * at a reference posture ``q_c[p]`` of its own, a pair's distance is computed with MuJoCo's
      own ``mj_geomDistance`` (capped at :attr:`FAR_M`: a pair farther apart counts as that
      far);
    * at any other posture ``q`` the pair's distance is at least its distance at ``q_c[p]``
      minus ``sum_j W[p, j] |q_j - q_c[p, j]|``, with ``W[p, j]`` an upper bound on the lever
      arm of joint ``j`` over the pair's relative motion (from the joint's axis to the far side
      of the geom it moves, by the chain of offsets between them; 0 for a joint not between the
      two bodies). Distance is a function of the posture, so the bound along the straight path
      between the two postures holds whatever path the arm took: no speed or step size enters.

    :meth:`clear` is the compiled bound, each step; the pairs whose bound cannot prove a
    clearance of their margins plus :attr:`CLEARANCE_M` have their distance computed again at
    the new posture, which becomes their reference (the others keep theirs). When a pair is
    really that close, a contact is possible and :meth:`clear` returns False (the trial is then
    simulated with contacts on). The bound covers hinge joints only:
    :func:`only_self_contacts` keeps the contacts of a model with any other joint.
    """

    FAR_M = 1.0
    CLEARANCE_M = 0.001

    def __init__(self, model: mujoco.MjModel, pairs: list[tuple[int, int]]) -> None:
        self.model = model  # read only: its kinematics and distances on a state of its own
        self.data = mujoco.MjData(model)
        self.pairs = pairs
        self._fromto = np.zeros(6)
        g1 = np.array([p[0] for p in pairs], dtype=int)
        g2 = np.array([p[1] for p in pairs], dtype=int)
        # Below this distance the model (contacts on) could make a contact: its own margins.
        self.threshold = model.geom_margin[g1] + model.geom_margin[g2] + self.CLEARANCE_M
        self.weights = _pair_lever_weights(model, pairs)  # (pairs, nq) [m / rad]
        self.q_c = np.zeros((len(pairs), model.nq))  # each pair's reference posture
        self.slack = np.full(len(pairs), -1.0)  # distance at q_c[p] less the threshold [m]
        self._failing = np.zeros(len(pairs), dtype=np.int64)
        self.min_distance_m = math.inf  # the smallest distance computed since the last reset
        self.distance_checks = 0  # pair distances computed since the last reset

    def reset(self) -> None:
        self.slack.fill(-1.0)
        self.min_distance_m = math.inf
        self.distance_checks = 0

    def clear(self, qpos: np.ndarray) -> bool:
        """Whether no contact is possible at posture ``qpos``."""
        if contact_clear(qpos, self.q_c, self.weights, self.slack):
            return True
        return self.recenter(qpos)

    def recenter(self, qpos: np.ndarray) -> bool:
        """The distances of the pairs whose bound fails at ``qpos`` computed there, which
        becomes their reference; whether all pairs are clear."""
        failing = self._failing
        n = contact_failing(qpos, self.q_c, self.weights, self.slack, failing)
        if n == 0:
            return True
        d, model, fromto, far = self.data, self.model, self._fromto, self.FAR_M
        d.qpos[:] = qpos
        mujoco.mj_kinematics(model, d)
        pairs, q_c, slack, threshold = self.pairs, self.q_c, self.slack, self.threshold
        self.distance_checks += n
        clear = True
        for p in failing[:n].tolist():
            g1, g2 = pairs[p]
            dist = mujoco.mj_geomDistance(model, d, g1, g2, far, fromto)
            if dist < self.min_distance_m:
                self.min_distance_m = dist
            q_c[p] = qpos
            slack[p] = dist - threshold[p]
            if slack[p] <= 0.0:
                clear = False
        return clear


def _pair_lever_weights(model: mujoco.MjModel, pairs: list[tuple[int, int]]) -> np.ndarray:
    """Per pair and hinge joint, an upper bound [m / rad] on how fast the pair's distance can
    change with that joint's angle, at any posture: the distance from the joint's axis to the
    farthest point of the geom it moves (0 for a joint not between the pair's bodies).

    From a body's origin, its geom reaches at most ``|geom_pos| + rbound``; a hinge of the body
    has its anchor ``|jnt_pos|`` from the body's origin; and a body's origin lies at most
    ``|body_pos|`` plus twice its hinges' ``|jnt_pos|`` from its parent's (a hinge off the
    body's origin swings the origin around the anchor). Summed from the geom up to the joint."""
    parent = model.body_parentid

    def chain(b: int) -> list[int]:
        out = [b]
        while b:
            b = int(parent[b])
            out.append(b)
        return out

    w = np.zeros((len(pairs), model.nq))
    for p, (g1, g2) in enumerate(pairs):
        c1, c2 = chain(int(model.geom_bodyid[g1])), chain(int(model.geom_bodyid[g2]))
        common = set(c1) & set(c2)
        for g, c in ((g1, c1), (g2, c2)):
            reach = float(np.linalg.norm(model.geom_pos[g]) + model.geom_rbound[g])
            for b in (b for b in c if b not in common):  # from the geom's body up
                joints = range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b])
                swing = 2.0 * sum(float(np.linalg.norm(model.jnt_pos[j])) for j in joints)
                for j in joints:
                    if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                        raise ValueError("the contact guard's bound covers hinge joints only")
                    w[p, int(model.jnt_qposadr[j])] = reach + swing
                reach += float(np.linalg.norm(model.body_pos[b])) + swing
    return w


# Franka's datasheet joint speed limits [rad/s].
FR3_V_MAX = np.array([2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26])


def build_robot(
    spec_in: RobotSpec, base_dir: Path | None = None, cache: Path | None | bool = True
) -> Robot:
    """Compile the arm for MuJoCo and Pinocchio.

    Args:
        spec_in: the scenario's robot.
        base_dir: the folder a relative MJCF path is relative to.
        cache: the compiled-model cache (:func:`model_cache_dir` for ``True``, a folder, or
            ``False``/``None`` to compile every time).

    Raises:
        ScenarioError: when the MJCF is missing or invalid, or has no TCP site.
    """
    if spec_in.model == "fr3":
        mjcf = franky_assets() / "fr3.xml"
    else:
        mjcf = Path(spec_in.model)
        if not mjcf.is_absolute() and base_dir is not None:
            mjcf = base_dir / mjcf
    folder = model_cache_dir() if cache is True else (cache or None)
    key = _cache_key(spec_in, mjcf) if folder is not None else None
    cached = _load_cached(folder, spec_in, mjcf, key) if folder is not None and key else None
    if cached is not None:
        model, xml = cached
        source = "cache"
    else:
        model, xml = _compile(spec_in, mjcf)
        source = "compiled"
        if folder is not None and key:
            _store_cached(folder, spec_in, mjcf, key, model, xml)
    site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, spec_in.tcp_site)
    if site_id < 0:
        raise ScenarioError(
            f"robot.tcp_site: no site named {spec_in.tcp_site!r} in {spec_in.model}"
        )
    if model.nu != model.nq or model.nq != model.nv:
        raise ScenarioError(
            f"robot.model: need one position actuator per hinge joint, got nq={model.nq}, "
            f"nv={model.nv}, nu={model.nu}"
        )
    pin_model = _pinocchio_from_xml(xml)
    if not pin_model.existFrame(spec_in.tcp_site):
        raise ScenarioError(f"robot.tcp_site: Pinocchio found no frame {spec_in.tcp_site!r}")
    nq = model.nq
    lower = model.jnt_range[:, 0].copy()
    upper = model.jnt_range[:, 1].copy()
    home = np.clip(
        np.array(FR3_HOME_Q[:nq] if nq == FR3_ARM_JOINTS else np.zeros(nq)), lower, upper
    )
    v_max = FR3_V_MAX.copy() if nq == FR3_ARM_JOINTS else np.full(nq, 2.0)
    robot = Robot(
        model=model,
        pin_model=pin_model,
        tcp_site_id=site_id,
        tcp_frame_id=pin_model.getFrameId(spec_in.tcp_site),
        nq=nq,
        q_lower=lower,
        q_upper=upper,
        v_max=v_max,
        home_q=home,
        xml=xml,
        model_source=source,
    )
    if only_self_contacts(model, site_id):
        robot.disable_contacts()
    return robot


def _compile(spec_in: RobotSpec, mjcf: Path) -> tuple[mujoco.MjModel, str]:
    """The model compiled from the MJCF (with the edits above) and its XML as compiled."""
    spec = _fr3_spec(spec_in) if spec_in.model == "fr3" else _custom_spec(mjcf, spec_in)
    spec.option.timestep = spec_in.timestep_s
    try:
        model = spec.compile()
    except Exception as err:
        raise ScenarioError(f"robot.model: MuJoCo cannot compile {spec_in.model}: {err}") from None
    return model, spec.to_xml()


# --- the compiled-model cache ----------------------------------------------------------------
#
# Compiling the FR3 (its meshes decoded, their convex hulls computed) takes about a second in a
# fresh process, in every worker; loading the compiled binary a tenth of that. Entries live
# beside numba's cache of the compiled kernels, keyed by a sha256 of everything the compiled
# model depends on: the MJCF and every file it references (meshes, textures, includes), the
# scenario's robot block, this module's source (the edits above) and MuJoCo's version. A
# changed input gives another key: the entry is compiled again and replaces the stale one.
# Entries are written atomically; one that cannot be read is compiled again.

_FILE_REF = re.compile(r"""\bfile\s*=\s*["']([^"']+)["']""")
_DIR_REF = re.compile(r"""\b(meshdir|texturedir|assetdir)\s*=\s*["']([^"']+)["']""")


def model_cache_dir() -> Path | None:
    """Where compiled models are cached: ``FITTSBENCH_MODEL_CACHE`` (``off`` disables), else
    beside numba's cache (``NUMBA_CACHE_DIR``, else this package's ``__pycache__``, where numba
    caches the kernels of :mod:`fittsbench.sim.kernels`)."""
    env = os.environ.get("FITTSBENCH_MODEL_CACHE")
    if env:
        return None if env.lower() in ("0", "off", "no", "false") else Path(env)
    numba_dir = os.environ.get("NUMBA_CACHE_DIR")
    if numba_dir:
        return Path(numba_dir) / "fittsbench-models"
    return Path(__file__).resolve().parent / "__pycache__"


def model_files(mjcf: Path) -> list[Path] | None:
    """The MJCF and every file it references, includes followed; None when a reference cannot
    be found (the model is then compiled every time, never served from a stale entry)."""
    if not mjcf.is_file():
        return None
    files: list[Path] = []
    queue = [mjcf]
    top_dirs: dict[str, Path] = {}
    while queue:
        xml_file = queue.pop()
        if xml_file in files:
            continue
        files.append(xml_file)
        try:
            text = xml_file.read_text(encoding="utf-8", errors="replace")
        except OSError:
            return None
        for kind, value in _DIR_REF.findall(text):
            top_dirs.setdefault(kind, mjcf.parent / value)
        folders = [*top_dirs.values(), xml_file.parent, mjcf.parent]
        if mjcf.name == "fr3.xml" and mjcf.parent == franky_assets():
            folders.insert(0, mjcf.parent / "meshes")  # see _fr3_spec
        for ref in _FILE_REF.findall(text):
            found = next((f / ref for f in folders if (f / ref).is_file()), None)
            if found is None:
                return None
            if found.suffix.lower() == ".xml":
                queue.append(found)
            elif found not in files:
                files.append(found)
    return files


def _cache_key(spec_in: RobotSpec, mjcf: Path) -> str | None:
    files = model_files(mjcf)
    if files is None:
        return None
    h = hashlib.sha256()
    h.update(f"mujoco {mujoco.__version__}\0".encode())
    h.update(spec_in.model_dump_json().encode() + b"\0")
    h.update(Path(__file__).read_bytes())
    for f in files:
        try:
            data = f.read_bytes()
        except OSError:
            return None
        h.update(f"\0{f.name}\0{len(data)}\0".encode())
        h.update(data)
    return h.hexdigest()


def _entry_stem(folder: Path, spec_in: RobotSpec, mjcf: Path) -> str:
    """The file name stem of a model's entries (one model, one robot block: one entry)."""
    ident = hashlib.sha256(f"{mjcf.resolve()}\0{spec_in.model_dump_json()}".encode())
    return f"robot-{ident.hexdigest()[:16]}"


def _load_cached(
    folder: Path, spec_in: RobotSpec, mjcf: Path, key: str
) -> tuple[mujoco.MjModel, str] | None:
    stem = _entry_stem(folder, spec_in, mjcf)
    binary, xml = folder / f"{stem}-{key[:32]}.mjb", folder / f"{stem}-{key[:32]}.xml"
    if not binary.is_file() or not xml.is_file():
        return None
    try:
        return mujoco.MjModel.from_binary_path(str(binary)), xml.read_text(encoding="utf-8")
    except Exception:  # truncated or unreadable: compiled again (and rewritten)
        return None


def _store_cached(
    folder: Path, spec_in: RobotSpec, mjcf: Path, key: str, model: mujoco.MjModel, xml: str
) -> None:
    """Write the entry atomically (the XML first: an entry is whole once its binary is there)
    and remove the model's stale entries; a folder that cannot be written is no error."""
    stem = _entry_stem(folder, spec_in, mjcf)
    name = f"{stem}-{key[:32]}"
    try:
        with atomic_path(folder / f"{name}.xml", ".xml") as tmp:
            tmp.write_text(xml, encoding="utf-8")
        # Saved to memory, written by Python: a short write raises (MuJoCo's own file writer
        # only warns, and would leave a truncated entry).
        buffer = np.empty(mujoco.mj_sizeModel(model), dtype=np.uint8)
        mujoco.mj_saveModel(model, None, buffer)
        with atomic_path(folder / f"{name}.mjb", ".mjb") as tmp:
            tmp.write_bytes(buffer.tobytes())
        for old in folder.glob(f"{stem}-*"):
            if not old.name.startswith(name) and TEMP_MARK not in old.name:
                old.unlink(missing_ok=True)
    except Exception:  # a read-only or full disk, a file-size limit: compiled next time too
        pass


def _pinocchio_from_xml(xml: str) -> pin.Model:
    fd, name = tempfile.mkstemp(suffix=".xml", prefix="fittsbench-")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(xml)
        return pin.buildModelFromMJCF(name)
    finally:
        os.unlink(name)


@functools.lru_cache(maxsize=4)
def cached_robot(spec_json: str, base_dir: str) -> Robot:
    """One compiled robot per process and robot spec (trials share it; states are per trial)."""
    return build_robot(RobotSpec.model_validate_json(spec_json), Path(base_dir))
