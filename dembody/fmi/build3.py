"""FMI 3.0 descriptions of the example FMUs (used by `dembody.fmi.build.build_fmu(..., fmi_version=3)`):
`modelDescription.xml` with Float64 variables and `sources/buildDescription.xml`.

The value references are the same as in the FMI 2.0 build (position in the model spec), so
`model_vars.h` is shared; FMI 3's independent variable `time` takes the next one (N_REALS,
`VR_TIME` in fmi3_framework.c). The binary is compiled from the same model source with
-DDEMBODY_FMI3, which makes it include fmi3_framework.c instead of fmi2_framework.c.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from dembody.fmi.models import DERIVATIVE, INPUT, OUTPUT, PARAMETER, STATE, FmuModelSpec

FRAMEWORK3 = "fmi3_framework.c"
DEFINE3 = "DEMBODY_FMI3"  # preprocessor switch of the model sources: include the FMI 3 framework


def _fmt(v: float) -> str:
    return repr(float(v))


def time_value_reference(spec: FmuModelSpec) -> int:
    """Value reference of the independent variable `time` (after all model variables)."""
    return len(spec.variables)


def model_description3(spec: FmuModelSpec, token: str) -> str:
    """FMI 3.0 modelDescription.xml for a model spec (model exchange and co-simulation interfaces,
    Float64 variables, `time` as the independent variable)."""
    from dembody._version import __version__

    ident = spec.identifier
    vr_of = {v.name: i for i, v in enumerate(spec.variables)}
    units = sorted({v.unit for v in spec.variables if v.unit} | {"s"})
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<fmiModelDescription fmiVersion="3.0" modelName={quoteattr(ident)} instantiationToken={quoteattr(token)}',
           f'  description={quoteattr(spec.description)} generationTool="dembody {__version__}"',
           '  variableNamingConvention="flat">',
           f'  <ModelExchange modelIdentifier="{ident}" canGetAndSetFMUState="true" canSerializeFMUState="true"/>',
           f'  <CoSimulation modelIdentifier="{ident}" canHandleVariableCommunicationStepSize="true"'
           ' canGetAndSetFMUState="true" canSerializeFMUState="true" hasEventMode="false"/>',
           '  <UnitDefinitions>']
    out += [f'    <Unit name={quoteattr(u)}/>' for u in units]
    out += ['  </UnitDefinitions>',
            '  <LogCategories>',
            '    <Category name="logEvents" description="instantiation and mode changes"/>',
            '    <Category name="logStatusError" description="errors"/>',
            '  </LogCategories>',
            f'  <DefaultExperiment startTime="0" stopTime="{_fmt(spec.stop_time)}" stepSize="{_fmt(spec.step_size)}"/>',
            '  <ModelVariables>',
            f'    <Float64 name="time" valueReference="{time_value_reference(spec)}" causality="independent"'
            ' variability="continuous" description="simulation time" unit="s"/>']
    for vr, v in enumerate(spec.variables):
        unit = f" unit={quoteattr(v.unit)}" if v.unit else ""
        head = f'name={quoteattr(v.name)} valueReference="{vr}" description={quoteattr(v.description)}'
        if v.kind == PARAMETER:
            tail = f'causality="parameter" variability="fixed" initial="exact" start="{_fmt(v.start)}"'
        elif v.kind == INPUT:
            tail = f'causality="input" variability="continuous" start="{_fmt(v.start)}"'
        elif v.kind in (STATE, OUTPUT):
            tail = 'causality="output" variability="continuous" initial="calculated"'
        else:
            tail = f'causality="local" variability="continuous" initial="calculated" derivative="{vr_of[v.of]}"'
        out.append(f'    <Float64 {head} {tail}{unit}/>')
    outputs = [vr for vr, v in enumerate(spec.variables) if v.kind in (STATE, OUTPUT)]
    ders = [vr for vr, v in enumerate(spec.variables) if v.kind == DERIVATIVE]
    out += ['  </ModelVariables>', '  <ModelStructure>']
    out += [f'    <Output valueReference="{vr}"/>' for vr in outputs]
    out += [f'    <ContinuousStateDerivative valueReference="{vr}"/>' for vr in ders]
    out += [f'    <InitialUnknown valueReference="{vr}"/>' for vr in sorted(outputs + ders)]
    out += ['  </ModelStructure>', '</fmiModelDescription>', '']
    return "\n".join(out)


def build_description3(spec: FmuModelSpec) -> str:
    """FMI 3.0 sources/buildDescription.xml: the model source (which includes the framework and
    model_vars.h) compiled as C99 with DEMBODY_FMI3 defined, linked with the C math library."""
    return "\n".join([
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<fmiBuildDescription fmiVersion="3.0">',
        f'  <BuildConfiguration modelIdentifier="{spec.identifier}">',
        '    <SourceFileSet language="C99">',
        f'      <SourceFile name={quoteattr(spec.source)}/>',
        f'      <PreprocessorDefinition name="{DEFINE3}" description="include fmi3_framework.c"/>',
        '    </SourceFileSet>',
        '    <Library name="m" external="true" description="C math library"/>',
        '  </BuildConfiguration>',
        '</fmiBuildDescription>',
        ''])
