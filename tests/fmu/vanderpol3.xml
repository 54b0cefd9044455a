<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="VanDerPol" description="The van der Pol oscillator (after the Reference-FMUs' VanDerPol; tests/fmu/vanderpol3.c)" generationTool="torsion tests" instantiationToken="{8c4e810f-3df3-4a00-8276-176fa3c9f003}">
  <CoSimulation modelIdentifier="VanDerPol" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true"/>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time"/>
    <Float64 name="x0" valueReference="1" causality="output" variability="continuous" initial="exact" start="2" description="the first state"/>
    <Float64 name="der(x0)" valueReference="2" causality="local" variability="continuous" initial="calculated" derivative="1"/>
    <Float64 name="x1" valueReference="3" causality="output" variability="continuous" initial="exact" start="0" description="the second state"/>
    <Float64 name="der(x1)" valueReference="4" causality="local" variability="continuous" initial="calculated" derivative="3"/>
    <Float64 name="mu" valueReference="5" causality="parameter" variability="fixed" initial="exact" start="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1"/>
    <Output valueReference="3"/>
    <ContinuousStateDerivative valueReference="2"/>
    <ContinuousStateDerivative valueReference="4"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="4"/>
  </ModelStructure>
</fmiModelDescription>
