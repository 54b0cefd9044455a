<?xml version="1.0" encoding="UTF-8"?>
<!-- The modelDescription of the harmonic oscillator x'' = -w^2 x + u of tests/fmu/me_models.c
     (MODEL=2, FMI 2.0, Model Exchange only), as tests/fmu_me.rs writes it: the FMU of compare's
     Model Exchange row (harness/perf/src/bin/compare.rs, option me). -->
<fmiModelDescription fmiVersion="2.0" modelName="oscillator" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f022}" numberOfEventIndicators="0">
<ModelExchange modelIdentifier="me_model" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
<ModelVariables>
<ScalarVariable name="w" valueReference="0" causality="parameter" variability="fixed"><Real start="3"/></ScalarVariable>
<ScalarVariable name="x" valueReference="1" causality="local" initial="exact"><Real start="1"/></ScalarVariable>
<ScalarVariable name="v" valueReference="2" causality="local" initial="exact"><Real start="0"/></ScalarVariable>
<ScalarVariable name="der(x)" valueReference="3" causality="local"><Real derivative="2"/></ScalarVariable>
<ScalarVariable name="der(v)" valueReference="4" causality="local"><Real derivative="3"/></ScalarVariable>
<ScalarVariable name="y" valueReference="5" causality="output"><Real/></ScalarVariable>
<ScalarVariable name="u" valueReference="6" causality="input"><Real start="0"/></ScalarVariable>
</ModelVariables>
<ModelStructure>
<Outputs>
<Unknown index="6" dependencies=""/>
</Outputs>
<Derivatives>
<Unknown index="4"/>
<Unknown index="5"/>
</Derivatives>
</ModelStructure>
</fmiModelDescription>
