"""dembody: coupled discrete-element (DEM) and multibody (MBS) simulation of bulk-handling machines.

SI units throughout (m, kg, s, N, Pa, J), float64 by default.

The public names below have one canonical path each, `dembody.<name>`:

    import dembody
    case = dembody.load_case("cases/hopper_discharge.yaml")
    sim = dembody.build_simulation(case)

They are loaded on first use, so `import dembody` stays cheap (it sets Numba's threading layer and
nothing more).
"""

import os as _os
from typing import TYPE_CHECKING

# Numba's TBB layer showed a per-launch cost that grew to milliseconds on this project's machines;
# OpenMP (then the workqueue) is preferred unless the user chose a layer.
# Passive waiting: with OpenMP's default spinning, two threads on a two-core machine that another
# process also uses ran each kernel up to 4x slower than one thread; passive waiting kept 1.9x.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

if "NUMBA_THREADING_LAYER" not in _os.environ:
    import numba as _numba

    _numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]
    _numba.config.THREADING_LAYER = "default"

from dembody._version import __version__  # noqa: E402  (after the threading layer is set)

#: public name -> the module that defines it (its one canonical home)
PUBLIC_HOMES = {
    "Case": "dembody.io.case",
    "CaseError": "dembody.io.schema",
    "ContactSettings": "dembody.engine.model",
    "CoupledSimulation": "dembody.coupling",
    "Material": "dembody.materials",
    "MaterialTable": "dembody.materials",
    "RigidBody": "dembody.bodies",
    "Simulation": "dembody.engine.simulation",
    "SimulationModel": "dembody.engine.model",
    "SimulationState": "dembody.engine.state",
    "build_coupled": "dembody.io.build",
    "build_machine": "dembody.io.build",
    "build_simulation": "dembody.io.build",
    "load_case": "dembody.io.case",
    "parse_case": "dembody.io.case",
    "run_case": "dembody.io.runner",
}

__all__ = ["Case", "CaseError", "ContactSettings", "CoupledSimulation", "Material", "MaterialTable", "RigidBody",
           "Simulation", "SimulationModel", "SimulationState", "__version__", "build_coupled", "build_machine", "build_simulation", "load_case", "parse_case",
           "run_case"]

if TYPE_CHECKING:  # for readers and type checkers; at run time the names load on first use
    from dembody.bodies import RigidBody
    from dembody.coupling import CoupledSimulation
    from dembody.engine.model import ContactSettings, SimulationModel
    from dembody.engine.simulation import Simulation
    from dembody.engine.state import SimulationState
    from dembody.io.build import build_coupled, build_machine, build_simulation
    from dembody.io.case import Case, load_case, parse_case
    from dembody.io.runner import run_case
    from dembody.io.schema import CaseError
    from dembody.materials import Material, MaterialTable


def __getattr__(name: str):
    home = PUBLIC_HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'dembody' has no attribute {name!r}; public names: {', '.join(__all__)}")
    import importlib

    value = getattr(importlib.import_module(home), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
