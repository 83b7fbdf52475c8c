"""MuJoCo Warp behind the env's physics seam (:mod:`hacl.envs.physics`): all envs are worlds of one Warp model.

Needs the ``gpu`` extra (``mujoco-warp``, ``warp-lang``). On Warp's CPU device every array the env holds is a
view of Warp's own memory. On a CUDA device the env's numpy arrays are host mirrors: each call uploads the
fields the env may have written and downloads the ones the engine changed, and the ``nstep`` physics steps
of one control step run as one captured CUDA graph (re-captured if the model's arrays change). Warp
computes in float32, MuJoCo's C engine in float64.
"""

from __future__ import annotations

import importlib.metadata
import logging

import mujoco
import numpy as np

from hacl.errors import HaclError


def check_versions(mujoco_version: str, warp_version: str) -> None:
    """Refuse, in one line, the pair known not to work: mujoco 4.2 or newer beside a mujoco-warp older than 4.2
    (mujoco-warp reads fields of the mujoco it was made for; mujoco 4.2.0 beside mujoco-warp 4.0.0 fails at the
    first step on a missing ``MjModel.nefm0dof``). The gpu extra pins the pair it was tested with."""
    release = tuple(int(part) for part in mujoco_version.split(".")[:2])
    if release >= (4, 2) and tuple(int(part) for part in warp_version.split(".")[:2]) < (4, 2):
        raise HaclError(
            f"mujoco {mujoco_version} does not work with mujoco-warp {warp_version}: install the tested pair "
            'with pip install -c constraints.txt -e ".[gpu]", or a mujoco-warp of the same release as mujoco'
        )


try:
    import mujoco_warp as mjw
    import warp as wp
except ImportError as err:  # pragma: no cover - depends on the install
    raise HaclError(f'the warp backend needs the gpu extra: pip install -e ".[gpu]" ({err})') from err
check_versions(mujoco.__version__, importlib.metadata.version("mujoco-warp"))

log = logging.getLogger(__name__)


class WarpPhysics:
    """``num_envs`` worlds of one MuJoCo Warp model on ``device`` ("cuda", "cuda:1", "cpu"; None: cuda if any).

    ``mirror`` (default: on any device but the CPU) keeps host copies of the arrays and syncs them around each
    call; on the CPU device it is off (views), and a test turns it on there to check the GPU path's copies.
    """

    def __init__(
        self, model: mujoco.MjModel, num_envs: int, device: str | None = None, mirror: bool | None = None
    ) -> None:
        wp.config.quiet = True
        self.device = wp.get_device(device or ("cuda" if wp.is_cuda_available() else "cpu"))
        self.mirror = not self.device.is_cpu if mirror is None else mirror
        self.num_envs = num_envs
        self.host_model = model
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        with wp.ScopedDevice(self.device):
            self.model = mjw.put_model(model)
            self.data = mjw.put_data(model, data, nworld=num_envs)
        welded_to_world = model.body_weldid[model.geom_bodyid] == 0
        self._static_geoms = np.flatnonzero(welded_to_world & (model.body_mocapid[model.geom_bodyid] == -1))
        self._data_views: dict[str, np.ndarray] = {}
        self._model_views: dict[str, np.ndarray] = {}
        self._graph = None
        self._graph_steps = 0
        self._capture_failed = False
        self.graph_captured = False
        """Whether the last step ran as a CUDA graph (False on the CPU device or where capture failed)."""

    def _host(self, array) -> np.ndarray:
        """The env's array for a Warp array: a view (CPU device) or a host mirror."""
        return array.numpy().copy() if self.mirror else array.numpy()

    def bind(self, name: str) -> np.ndarray:
        if name not in self._data_views:
            self._data_views[name] = self._host(getattr(self.data, name))
        return self._data_views[name]

    def expand(self, name: str) -> np.ndarray:
        if name not in self._model_views:
            model_value = getattr(self.model, name).numpy()
            per_env = np.repeat(model_value[:1], self.num_envs, axis=0)
            array = wp.array(per_env, dtype=getattr(self.model, name).dtype, device=self.device)
            setattr(self.model, name, array)
            self._model_views[name] = self._host(array)
            self._graph = None  # the captured graph points at the old array
        return self._model_views[name]

    def _upload(self, model_fields: bool = False) -> None:
        if not self.mirror:
            return
        for name, view in self._data_views.items():
            getattr(self.data, name).assign(view)
        if model_fields:
            for name, view in self._model_views.items():
                getattr(self.model, name).assign(view)

    def _download(self) -> None:
        if not self.mirror:
            return
        for name, view in self._data_views.items():
            view[:] = getattr(self.data, name).numpy()

    def reset(self, ids: np.ndarray, keyframe: int) -> None:
        """Clear these worlds (MuJoCo's defaults), then put them in ``keyframe``'s state."""
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[ids] = True
        self._upload()
        with wp.ScopedDevice(self.device):
            mjw.reset_data(self.model, self.data, reset=wp.array(mask, dtype=bool))
        self._download()
        m = self.host_model
        for name, value in (("qpos", m.key_qpos), ("qvel", m.key_qvel), ("ctrl", m.key_ctrl), ("time", m.key_time)):
            self.bind(name)[ids] = value[keyframe]
        self._upload()

    def forward(self, ids: np.ndarray | None = None) -> None:
        """Every world's derived quantities (positions, contacts, sensors) from its state: cheaper on a GPU
        than picking worlds, and the same for the others."""
        self._upload()
        with wp.ScopedDevice(self.device):
            mjw.forward(self.model, self.data)
        self._download()

    def set_const(self, ids: np.ndarray | None = None) -> None:
        """Derived model constants after per-env fields changed. Warp places geoms fixed to the world once, when
        the data is made, so a moved one (a parked terrain) is placed here: the world frame is the identity."""
        if "geom_pos" in self._model_views:
            self.bind("geom_xpos")[:, self._static_geoms] = self._model_views["geom_pos"][:, self._static_geoms]
        self._upload(model_fields=True)
        with wp.ScopedDevice(self.device):
            mjw.set_const(self.model, self.data)
        self._download()

    def _steps(self, nstep: int) -> None:
        for _ in range(nstep):
            mjw.step(self.model, self.data)

    def step(self, nstep: int) -> np.ndarray:
        self._upload(model_fields=True)  # a per-env model field may change between steps (the damping warm-up's)
        self.advance(nstep)
        self._download()
        return np.zeros(self.num_envs, dtype=bool)  # Warp refuses nothing: the env's own checks find blow-ups

    def advance(self, nstep: int) -> None:
        """The physics steps alone, on the device (a CUDA graph there), with no host copies; returns when done."""
        with wp.ScopedDevice(self.device):
            if self.device.is_cuda:
                self._step_graph(nstep)
            else:
                self._steps(nstep)
            wp.synchronize_device(self.device)

    def _step_graph(self, nstep: int) -> None:
        """Replay the captured graph; the first step of a new shape runs plainly (compiling) and is captured."""
        if self._graph is not None and self._graph_steps == nstep:
            wp.capture_launch(self._graph)
            self.graph_captured = True
            return
        self._steps(nstep)
        self.graph_captured = False
        if self._capture_failed:
            return
        try:
            with wp.ScopedCapture(device=self.device) as capture:  # records the launches, runs nothing
                self._steps(nstep)
            self._graph, self._graph_steps = capture.graph, nstep
        except Exception as err:
            log.warning("CUDA graph capture failed (%s); stepping without a graph", err)
            self._capture_failed = True
