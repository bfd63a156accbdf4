"""FMI 2.0 machine models through FMPy: `MachineFmu` (co-simulation and model exchange), the
variable map of a case (`FmuVariableMap`), and the example FMUs built from the C sources in
`dembody/fmi/sources/` (`build_fmus`, CLI `dembody fmu build`). See docs/machine_models.md."""

from dembody.fmi.build import FmuBuildError, build_fmu, build_fmus
from dembody.fmi.machine import FmuError, MachineFmu, open_model_description
from dembody.fmi.variable_map import FmuVariableMap, FmuVariableMapError, parse_variable_map

__all__ = ["FmuBuildError", "FmuError", "FmuVariableMap", "FmuVariableMapError", "MachineFmu", "build_fmu",
           "build_fmus", "open_model_description", "parse_variable_map"]
