<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Feedthrough" description="Every output is its input, one pair per type, and arrays (after the Reference-FMUs' Feedthrough; tests/fmu/feedthrough3.c)" generationTool="torsion tests" instantiationToken="{8c4e810f-3df3-4a00-8276-176fa3c9f004}">
  <CoSimulation modelIdentifier="Feedthrough" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true"/>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="Float64_fixed_parameter" valueReference="5" causality="parameter" variability="fixed" start="0"/>
    <Float64 name="Float64_tunable_parameter" valueReference="6" causality="parameter" variability="tunable" start="0"/>
    <Float32 name="Float32_continuous_input" valueReference="1" causality="input" variability="continuous" start="0"/>
    <Float32 name="Float32_continuous_output" valueReference="2" causality="output" variability="continuous"/>
    <Float64 name="Float64_continuous_input" valueReference="7" causality="input" variability="continuous" start="0"/>
    <Float64 name="Float64_continuous_output" valueReference="8" causality="output" variability="continuous"/>
    <Float64 name="Float64_discrete_input" valueReference="9" causality="input" variability="discrete" start="0"/>
    <Float64 name="Float64_discrete_output" valueReference="10" causality="output" variability="discrete"/>
    <Int8 name="Int8_input" valueReference="11" causality="input" variability="discrete" start="0"/>
    <Int8 name="Int8_output" valueReference="12" causality="output" variability="discrete"/>
    <UInt8 name="UInt8_input" valueReference="13" causality="input" variability="discrete" start="0"/>
    <UInt8 name="UInt8_output" valueReference="14" causality="output" variability="discrete"/>
    <Int16 name="Int16_input" valueReference="15" causality="input" variability="discrete" start="0"/>
    <Int16 name="Int16_output" valueReference="16" causality="output" variability="discrete"/>
    <UInt16 name="UInt16_input" valueReference="17" causality="input" variability="discrete" start="0"/>
    <UInt16 name="UInt16_output" valueReference="18" causality="output" variability="discrete"/>
    <Int32 name="Int32_input" valueReference="19" causality="input" variability="discrete" start="0"/>
    <Int32 name="Int32_output" valueReference="20" causality="output" variability="discrete"/>
    <UInt32 name="UInt32_input" valueReference="21" causality="input" variability="discrete" start="0"/>
    <UInt32 name="UInt32_output" valueReference="22" causality="output" variability="discrete"/>
    <Int64 name="Int64_input" valueReference="23" causality="input" variability="discrete" start="0"/>
    <Int64 name="Int64_output" valueReference="24" causality="output" variability="discrete"/>
    <UInt64 name="UInt64_input" valueReference="25" causality="input" variability="discrete" start="0"/>
    <UInt64 name="UInt64_output" valueReference="26" causality="output" variability="discrete"/>
    <Boolean name="Boolean_input" valueReference="27" causality="input" variability="discrete" start="false"/>
    <Boolean name="Boolean_output" valueReference="28" causality="output" variability="discrete"/>
    <UInt64 name="n" valueReference="30" causality="structuralParameter" variability="fixed" start="2" description="extent of counts"/>
    <Float64 name="Float64_array_input" valueReference="31" causality="input" variability="continuous" start="0 0 0"><Dimension start="3"/></Float64>
    <Float64 name="Float64_array_output" valueReference="32" causality="output" variability="continuous"><Dimension start="3"/></Float64>
    <Float64 name="gains" valueReference="33" causality="parameter" variability="fixed" start="1 2 3"><Dimension start="3"/></Float64>
    <Float64 name="scaled" valueReference="34" causality="output" variability="continuous" description="gains[i] * Float64_continuous_input"><Dimension start="3"/></Float64>
    <Int32 name="counts" valueReference="35" causality="output" variability="discrete" description="Int32_input + j"><Dimension valueReference="30"/></Int32>
    <Int64 name="big" valueReference="36" causality="parameter" variability="fixed" start="9007199254740993" description="2^53 + 1"/>
    <Int64 name="wide" valueReference="37" causality="output" variability="discrete" description="big - 1 + Int64_input"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="1"/>
    <Output valueReference="8" dependencies="7"/>
    <Output valueReference="10" dependencies="9"/>
    <Output valueReference="12" dependencies="11"/>
    <Output valueReference="14" dependencies="13"/>
    <Output valueReference="16" dependencies="15"/>
    <Output valueReference="18" dependencies="17"/>
    <Output valueReference="20" dependencies="19"/>
    <Output valueReference="22" dependencies="21"/>
    <Output valueReference="24" dependencies="23"/>
    <Output valueReference="26" dependencies="25"/>
    <Output valueReference="28" dependencies="27"/>
    <Output valueReference="32" dependencies="31"/>
    <Output valueReference="34" dependencies="7"/>
    <Output valueReference="35" dependencies="19"/>
    <Output valueReference="37" dependencies="23"/>
    <InitialUnknown valueReference="2" dependencies="1"/>
    <InitialUnknown valueReference="8" dependencies="7"/>
    <InitialUnknown valueReference="10" dependencies="9"/>
    <InitialUnknown valueReference="12" dependencies="11"/>
    <InitialUnknown valueReference="14" dependencies="13"/>
    <InitialUnknown valueReference="16" dependencies="15"/>
    <InitialUnknown valueReference="18" dependencies="17"/>
    <InitialUnknown valueReference="20" dependencies="19"/>
    <InitialUnknown valueReference="22" dependencies="21"/>
    <InitialUnknown valueReference="24" dependencies="23"/>
    <InitialUnknown valueReference="26" dependencies="25"/>
    <InitialUnknown valueReference="28" dependencies="27"/>
    <InitialUnknown valueReference="32" dependencies="31"/>
    <InitialUnknown valueReference="34" dependencies="7"/>
    <InitialUnknown valueReference="35" dependencies="19"/>
    <InitialUnknown valueReference="37" dependencies="23"/>
  </ModelStructure>
</fmiModelDescription>
