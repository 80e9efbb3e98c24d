"""auv: fast batch simulation of autonomous underwater vehicles, and identification of their
dynamics from logged data.

The heavy lifting is Rust (the ``auv-core`` and ``auv-ident`` crates, reached through the native
module ``auv._auv``); this package converts to and from numpy and pandas. Names follow SNAME
(``u v w p q r``, ``x y z phi theta psi``, ``delta_r``...), units are SI, angles radians.

>>> import auv
>>> v = auv.load_vehicle("remus100")
>>> v.input_names
['n', 'delta_r', 'delta_s']
"""

from auv._auv import (
    AuvError,
    DataError,
    IdentificationError,
    IntegrationError,
    LinearizationError,
    ScenarioError,
    VehicleError,
    __version__,
)
from auv._ident import AtBoundWarning, Diagnosis, Identification, diagnose, identify
from auv._linear import Linearization, linearize
from auv._log import inspect_log, read_log
from auv._scenario import Scenario, load_scenario, simulate
from auv._sweep import sweep
from auv._vehicle import Vehicle, load_vehicle, shipped_vehicles
from auv import dask  # noqa: E402  (distributed sweeps; imports Dask only when used)

__all__ = [
    "AtBoundWarning",
    "AuvError",
    "DataError",
    "Diagnosis",
    "Identification",
    "IdentificationError",
    "IntegrationError",
    "Linearization",
    "LinearizationError",
    "Scenario",
    "ScenarioError",
    "Vehicle",
    "VehicleError",
    "__version__",
    "diagnose",
    "identify",
    "inspect_log",
    "linearize",
    "load_scenario",
    "load_vehicle",
    "read_log",
    "shipped_vehicles",
    "simulate",
    "sweep",
    "dask",
]
