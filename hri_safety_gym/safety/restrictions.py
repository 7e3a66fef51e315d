"""The compared methods M-1 and M-2 (dissertation section 3.3.3).

Both use AVM's thresholds (:class:`~hri_safety_gym.safety.avm.AVMParams`) and, like AVM, cap every
evaluated point at V_safe when the human is far. By default they see the closest pair only, as in
the dissertation (M-1 "when the distance between the closest points is less than D_max"; M-2 is
compared with M-3, the closest-pair AVM); ``points="all"`` evaluates every pair as M-4 does.
"""

from __future__ import annotations

import numpy as np

from hri_safety_gym.errors import ParameterError, check_choice
from hri_safety_gym.safety import kernels
from hri_safety_gym.safety.avm import AVMParams
from hri_safety_gym.safety.filters import PairSpeedFilter
from hri_safety_gym.safety.geometry import DEFAULT_GEOMETRY, PAIR_SELECTIONS, Pairs


class _ThresholdFilter(PairSpeedFilter):
    def __init__(self, params: AVMParams | None, points: str, restricts: bool,
                 geometry: str) -> None:
        self.params = AVMParams() if params is None else params
        if not isinstance(self.params, AVMParams):
            raise ParameterError(f"params must be AVMParams, got {type(self.params).__name__}")
        super().__init__(self.params.v_safe,
                         check_choice("pair selection", points, PAIR_SELECTIONS),
                         restrict_below=self.params.d_max if restricts else -np.inf,
                         geometry=geometry)

    @property
    def _kernel_params(self) -> tuple[float, float, float, bool]:
        return self.params.d_min, self.params.d_max, 0.0, False


class StopInWorkspaceFilter(_ThresholdFilter):
    """M-1: stop (s = 0) whenever a pair's clearance is below D_max, else cap at V_safe."""

    method = "M-1"

    def __init__(self, params: AVMParams | None = None, points: str = "closest",
                 geometry: str = DEFAULT_GEOMETRY) -> None:
        super().__init__(params, points, restricts=False, geometry=geometry)
        self.stop_below = self.params.d_max


class DistanceScalingFilter(_ThresholdFilter):
    """M-2: v_limit = clip((d - D_min) / (D_max - D_min), 0, 1) V_safe, direction ignored."""

    method = "M-2"
    limit_kind = kernels.LIMIT_RAMP

    def __init__(self, params: AVMParams | None = None, points: str = "closest",
                 geometry: str = DEFAULT_GEOMETRY) -> None:
        super().__init__(params, points, restricts=True, geometry=geometry)

    def limit(self, pairs: Pairs, velocity: np.ndarray, speed: np.ndarray) -> np.ndarray:
        """Linear ramp from 0 at D_min to 1 at D_max of the clearance."""
        p = self.params
        return np.clip((pairs.clearance - p.d_min) / (p.d_max - p.d_min), 0.0, 1.0)
