# Type stub of the btfkit Python module (python/*.cpp): what editors complete and check.
# Directions are (theta, phi) in degrees; images are linear float32 (H, W, C) arrays;
# tensors are (V, L, H, W, C) over views and lights.
import os
import pathlib
from typing import Iterator, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike[str]]
DirectionLike = npt.ArrayLike  # (theta, phi) in degrees, or (..., 2) of them
Float32Array = npt.NDArray[np.float32]
Float64Array = npt.NDArray[np.float64]

class Sampling:
    """The view and light directions a BTF is measured at."""

    @property
    def name(self) -> str: ...
    @property
    def views(self) -> Float64Array:
        """(V, 2) float64: view directions (theta, phi) in degrees."""
    @property
    def lights(self) -> Float64Array:
        """(L, 2) float64: light directions (theta, phi) in degrees."""
    @property
    def pair_count(self) -> int: ...

def sampling(name_or_path: PathLike) -> Sampling:
    """A preset ("tensortextures-777", "bonn-81") or a ring-list YAML file."""

class Schedule:
    """A capture schedule (btfkit.schedule/1)."""

    @staticmethod
    def load(path: PathLike) -> Schedule: ...
    def save(self, path: PathLike) -> None: ...
    def to_yaml(self) -> str: ...
    def summary(self) -> str: ...
    @property
    def rig(self) -> str: ...
    @property
    def sampling(self) -> Sampling: ...
    @property
    def order(self) -> str: ...
    @property
    def steps(self) -> np.ndarray:
        """Structured: view, light (int32), turntable, camera_tilt, light_azimuth,
        light_tilt (degrees), move_s, t_s (seconds)."""
    @property
    def excluded(self) -> list[Tuple[int, int, str]]: ...
    @property
    def moves_s(self) -> float: ...
    @property
    def total_s(self) -> float: ...
    def __len__(self) -> int: ...

def plan(
    rig: PathLike = "arm4",
    sampling: Union[Sampling, PathLike] = "tensortextures-777",
    *,
    order: str = "optimized",
    seed: int = 1,
) -> Schedule: ...
@overload
def render(
    surface: str,
    view: DirectionLike,
    light: DirectionLike,
    *,
    size: int = 256,
    spp: int = 4,
    seed: int = 1,
    shadows: bool = True,
    interreflection: bool = False,
    light_radius: float = 0.0,
    irradiance: float = 1.0,
) -> Float32Array:
    """One capture: (H, W, 3) float32."""

@overload
def render(
    surface: str,
    view: None = None,
    light: None = None,
    *,
    sampling: Union[Sampling, PathLike],
    size: int = 256,
    spp: int = 4,
    seed: int = 1,
    shadows: bool = True,
    interreflection: bool = False,
    light_radius: float = 0.0,
    irradiance: float = 1.0,
) -> Tuple[Float32Array, Float64Array, Float64Array]:
    """Every pair of a sampling: (images (V, L, H, W, 3), views (V, 2), lights (L, 2))."""

class Sample:
    """One (view, light) entry of a dataset."""

    @property
    def view(self) -> int: ...
    @property
    def light(self) -> int: ...
    @property
    def view_direction(self) -> Float64Array: ...
    @property
    def light_direction(self) -> Float64Array: ...
    @property
    def view_achieved(self) -> Float64Array: ...
    @property
    def light_achieved(self) -> Float64Array: ...
    @property
    def status(self) -> str: ...
    @property
    def file(self) -> str: ...
    @property
    def reason(self) -> str: ...
    @property
    def image(self) -> Optional[Float32Array]:
        """(H, W, C) view into Dataset.data, or None when not captured."""

class Dataset:
    """A dataset folder (btfkit.dataset/1); images loaded on first use, without copies."""

    def __init__(self, path: PathLike) -> None: ...
    def load(self) -> Dataset: ...
    @property
    def loaded(self) -> bool: ...
    @property
    def path(self) -> pathlib.Path: ...
    @property
    def name(self) -> str: ...
    @property
    def sampling(self) -> Sampling: ...
    @property
    def rig(self) -> str: ...
    @property
    def camera(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def shape(self) -> Tuple[int, int, int, int, int]:
        """(V, L, H, W, C)."""
    @property
    def views(self) -> Float64Array: ...
    @property
    def lights(self) -> Float64Array: ...
    @property
    def status(self) -> npt.NDArray[np.str_]:
        """(V, L): 'captured', 'missing' or 'excluded'."""
    @property
    def captured(self) -> npt.NDArray[np.bool_]:
        """(V, L) bool."""
    @property
    def achieved(self) -> Float64Array:
        """(V, L, 4): view theta, phi, light theta, phi in degrees."""
    @property
    def data(self) -> Float32Array:
        """(V, L, H, W, C) float32 read-only view; ``data.base`` is the dataset."""
    def __len__(self) -> int: ...
    def __iter__(self) -> Iterator[Sample]: ...
    def __getitem__(self, view_light: Tuple[int, int]) -> Sample: ...

class FitStatistics:
    """How well a model fits the tensor it was fitted to."""

    @property
    def data_energy(self) -> float: ...
    @property
    def residual_energy(self) -> float: ...
    @property
    def discarded_energy(self) -> float: ...
    @property
    def peak(self) -> float: ...
    @property
    def rmse(self) -> float: ...
    @property
    def psnr_db(self) -> float: ...
    @property
    def missing(self) -> int: ...
    @property
    def completion_iterations(self) -> int: ...
    @property
    def completion_change(self) -> float: ...
    @property
    def hooi_sweeps(self) -> int: ...
    @property
    def relative_error(self) -> float: ...

class Evaluation:
    """Errors of a model on a dataset, beside the baselines (as `btf eval`)."""

    @property
    def methods(self) -> list[str]: ...
    @property
    def summary(self) -> dict[str, dict[str, float]]: ...
    @property
    def samples(self) -> npt.NDArray[np.int32]:
        """(S, 2): (view, light) ids of the scored samples."""
    @property
    def rmse(self) -> Float64Array:
        """(S, M): RMSE per sample and method."""
    @property
    def peak(self) -> float: ...
    @property
    def pca_components(self) -> int: ...
    def table(self, per_sample: bool = False) -> str: ...
    def csv(self) -> str: ...

class Model:
    """A TensorTexture; arrays are read-only views of the model's memory."""

    @staticmethod
    def load(path: PathLike) -> Model: ...
    def save(self, path: PathLike) -> None: ...
    def synthesize(
        self,
        view: DirectionLike,
        light: DirectionLike,
        *,
        out: Optional[Float32Array] = None,
    ) -> Float32Array:
        """float32 (..., H, W, C) for directions broadcast to (..., 2)."""
    def evaluate(self, dataset: Dataset, train: Optional[Dataset] = None) -> Evaluation: ...
    @property
    def shape(self) -> Tuple[int, int, int]:
        """(H, W, C)."""
    @property
    def channel_layout(self) -> str: ...
    @property
    def views(self) -> Float64Array: ...
    @property
    def lights(self) -> Float64Array: ...
    @property
    def ranks(self) -> Tuple[int, int, int]: ...
    @property
    def U_view(self) -> Float32Array:
        """(V, rv)."""
    @property
    def U_light(self) -> Float32Array:
        """(L, rl)."""
    @property
    def basis(self) -> Float32Array:
        """(rv, rl, H, W, C)."""
    @property
    def U_pixel(self) -> Optional[Float32Array]: ...
    @property
    def Z(self) -> Optional[Float32Array]: ...
    @property
    def spectrum_view(self) -> Float64Array: ...
    @property
    def spectrum_light(self) -> Float64Array: ...
    @property
    def spectrum_pixel(self) -> Float64Array: ...
    @property
    def stats(self) -> FitStatistics: ...
    @property
    def stored_values(self) -> int: ...

def fit(
    data: Union[Dataset, npt.ArrayLike],
    ranks: Optional[Sequence[int]] = None,
    energy: Optional[float] = None,
    hooi: int = 0,
    mask: Optional[npt.ArrayLike] = None,
    *,
    views: Optional[npt.ArrayLike] = None,
    lights: Optional[npt.ArrayLike] = None,
    completion_tolerance: float = 1e-4,
    completion_iterations: int = 100,
    completion_early_stop: bool = True,
) -> Model:
    """Fits a TensorTexture (ST-HOSVD, optional HOOI, completion of absent samples)."""

def read_image(path: PathLike) -> Float32Array: ...
def write_image(
    path: PathLike,
    image: npt.ArrayLike,
    *,
    exposure: float = 1.0,
    pixel_format: str = "half",
) -> None: ...
