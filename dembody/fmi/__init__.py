"""FMI 2.0 and 3.0 machine models through FMPy: `MachineFmu` (FMI 2.0) and `MachineFmu3` (FMI 3.0),
co-simulation and model exchange, `open_fmu_machine` (picks by the FMU's fmiVersion), the variable
map of a case (`FmuVariableMap`, the same for both versions), and the example FMUs built from the C
sources in `dembody/fmi/sources/` (`build_fmus`, CLI `dembody fmu build [--fmi 3]`). See
docs/machine_models.md."""

from dembody.fmi.build import FmuBuildError, build_fmu, build_fmus
from dembody.fmi.machine import FmuError, MachineFmu, open_model_description
from dembody.fmi.machine3 import MachineFmu3, open_fmu_machine
from dembody.fmi.variable_map import FmuVariableMap, FmuVariableMapError, parse_variable_map

__all__ = ["FmuBuildError", "FmuError", "FmuVariableMap", "FmuVariableMapError", "MachineFmu", "MachineFmu3",
           "build_fmu", "build_fmus", "open_fmu_machine", "open_model_description", "parse_variable_map"]
