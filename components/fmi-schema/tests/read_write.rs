//! The reader and writer: what a description says is what is read, written text reads back to the
//! same description, and bad values, duplicates and oversized files are refused by name and position.
use torsion_fmi_schema::*;

const FMI2: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="m" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canBeInstantiatedOnlyOncePerProcess="true"/>
  <UnitDefinitions>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/><DisplayUnit name="rpm" factor="9.549296585513721"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions><SimpleType name="Torque"><Real unit="N.m" min="-5" max="5"/></SimpleType>
    <SimpleType name="Mode"><Enumeration><Item name="off" value="0"/><Item name="on" value="1"/></Enumeration></SimpleType></TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="9" causality="independent"><Real/></ScalarVariable>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed" initial="exact"><Real start="2" min="0"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input"><Real start="0" declaredType="Torque"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output"><Real unit="rad/s" displayUnit="rpm"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="3" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="7" causality="local"><Real derivative="5"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="4" causality="parameter" variability="fixed"><String start="a&amp;b"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="5" causality="parameter" variability="fixed"><Integer start="-3"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="6" causality="local"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="8" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="4" dependencies="3"/><Unknown index="5" dependencies="" dependenciesKind=""/></Outputs>
    <Derivatives><Unknown index="6" dependencies="5" dependenciesKind="dependent"/></Derivatives>
    <InitialUnknowns><Unknown index="4"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

const FMI3: &str = r#"<fmiModelDescription fmiVersion="3.0" modelName="m3" instantiationToken="t" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="m3" needsCompletedIntegratorStep="true"/>
  <CoSimulation modelIdentifier="m3" fixedInternalStepSize="1e-3" canGetAndSetFMUState="true" canSerializeFMUState="true" hasEventMode="false" providesIntermediateUpdate="true"/>
  <ScheduledExecution modelIdentifier="m3" canBeInstantiatedOnlyOncePerProcess="true"/>
  <TypeDefinitions><Float64Type name="Angle" unit="rad" nominal="1"/></TypeDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt32 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="J" valueReference="2" causality="parameter" variability="fixed" start="1 2.5 3"><Dimension valueReference="1"/></Float64>
    <Float32 name="y" valueReference="3" causality="output"/>
    <Int8 name="i8" valueReference="4" causality="input" start="-128"/>
    <UInt8 name="u8" valueReference="5" causality="input" start="255"/>
    <Int16 name="i16" valueReference="6" causality="input" start="-32768"/>
    <UInt16 name="u16" valueReference="7" causality="output"/>
    <Int32 name="i32" valueReference="8" causality="input" start="-2147483648"/>
    <UInt32 name="u32" valueReference="9" causality="input" start="4294967295"/>
    <Int64 name="i64" valueReference="10" causality="input" start="9007199254740993"/>
    <UInt64 name="u64" valueReference="11" causality="input" start="18446744073709551615"/>
    <Boolean name="b" valueReference="12" causality="input" start="false"/>
    <String name="s" valueReference="13" causality="parameter" variability="fixed"><Start value="hello"/></String>
    <Binary name="bin" valueReference="14" causality="input"><Start value="0aFF"/></Binary>
    <Clock name="tick" valueReference="15" causality="input" intervalVariability="constant" intervalDecimal="0.01"/>
    <Float64 name="x" valueReference="16" causality="output" clocks="15" declaredType="Angle"><Dimension start="2"/><Dimension start="2"/></Float64>
    <Enumeration name="e" valueReference="17" causality="parameter" variability="fixed" declaredType="Angle" start="2"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies="4 12" dependenciesKind="dependent constant"/>
    <Output valueReference="7"/>
    <Output valueReference="16" dependencies=""/>
    <InitialUnknown valueReference="3"/>
  </ModelStructure>
</fmiModelDescription>"#;

fn without_positions(mut md: ModelDescription) -> ModelDescription {
    for v in &mut md.variables {
        v.position = (0, 0);
    }
    md
}

#[test]
fn fmi2_attributes_types_units_and_index_references_are_read_as_value_references() {
    let m = read(FMI2).unwrap();
    assert_eq!((m.fmi_version, m.token.as_str(), m.number_of_event_indicators), (FmiVersion::Fmi2, "{g}", Some(0)));
    let cs = m.co_simulation().unwrap();
    assert!(cs.can_handle_variable_communication_step_size && cs.can_get_and_set_fmu_state);
    assert!(cs.can_be_instantiated_only_once_per_process && !cs.can_serialize_fmu_state);
    assert_eq!(m.default_experiment.unwrap().stop_time, Some(3.0));
    let rpm = &m.unit("rad/s").unwrap().display_units[0];
    assert_eq!((rpm.name.as_str(), rpm.factor), ("rpm", Some(9.549296585513721)));
    assert_eq!(m.unit("rad/s").unwrap().base_unit.unwrap().exponents, [0, 0, -1, 0, 0, 0, 0, 1]);
    let td = m.type_def("Torque").unwrap();
    assert_eq!((td.attrs.unit.as_deref(), td.attrs.min.clone()), (Some("N.m"), Some(Value::Float(-5.0))));
    assert_eq!(m.type_def("Mode").unwrap().items[1].name, "on");
    let names: Vec<_> = m.variables.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["time", "k", "u", "y", "x", "der(x)", "label", "n", "on", "mode"]);
    let v = |n: &str| m.variables.iter().find(|v| v.name == n).unwrap();
    assert_eq!(v("k").start, [Value::Float(2.0)]);
    assert_eq!(v("label").start, [Value::Str("a&b".into())]);
    assert_eq!((v("n").ty, v("n").start.clone()), (VarType::Int32, vec![Value::Int(-3)]));
    assert_eq!(v("on").start, [Value::Bool(true)]);
    assert_eq!((v("mode").ty, v("mode").declared_type.as_deref()), (VarType::Enumeration, Some("Mode")));
    assert_eq!(v("u").variability(), Variability::Continuous);
    assert_eq!(v("on").variability(), Variability::Discrete);
    assert_eq!(v("y").attrs.display_unit.as_deref(), Some("rpm"));
    // derivative="5": the 5th variable, x (vr 3).
    assert_eq!(v("der(x)").derivative, Some(3));
    assert_eq!(v("k").position, (12, 5));
    let ms = &m.model_structure;
    assert_eq!((ms.outputs[0].value_reference, ms.outputs[0].dependencies.clone()), (2, Some(vec![1])));
    assert_eq!(ms.outputs[1].dependencies, Some(vec![]));
    assert_eq!((ms.derivatives[0].value_reference, ms.derivatives[0].dependencies.clone()), (7, Some(vec![3])));
    assert_eq!(ms.initial_unknowns[0].dependencies, None);
}

#[test]
fn fmi3_every_type_arrays_clocks_and_the_three_interfaces_are_read() {
    let m = read(FMI3).unwrap();
    assert_eq!(
        m.interfaces.iter().map(|i| i.kind).collect::<Vec<_>>(),
        [InterfaceKind::ModelExchange, InterfaceKind::CoSimulation, InterfaceKind::ScheduledExecution]
    );
    let cs = m.co_simulation().unwrap();
    assert_eq!((cs.fixed_internal_step_size, cs.has_event_mode), (Some(1e-3), Some(false)));
    assert!(cs.provides_intermediate_update && cs.can_serialize_fmu_state);
    assert!(m.interface(InterfaceKind::ModelExchange).unwrap().needs_completed_integrator_step);
    assert!(m.interface(InterfaceKind::ScheduledExecution).unwrap().can_be_instantiated_only_once_per_process);
    let types: Vec<_> = m.variables.iter().map(|v| v.ty).collect();
    use VarType::*;
    assert_eq!(
        types,
        [
            Float64,
            UInt32,
            Float64,
            Float32,
            Int8,
            UInt8,
            Int16,
            UInt16,
            Int32,
            UInt32,
            Int64,
            UInt64,
            Boolean,
            String,
            Binary,
            Clock,
            Float64,
            Enumeration
        ]
    );
    let v = |n: &str| m.variables.iter().find(|v| v.name == n).unwrap();
    assert_eq!(v("J").dimensions, [Dimension::Parameter(1)]);
    assert_eq!(v("J").start, [Value::Float(1.0), Value::Float(2.5), Value::Float(3.0)]);
    assert_eq!(v("x").dimensions, [Dimension::Fixed(2), Dimension::Fixed(2)]);
    assert_eq!(v("n").causality, Causality::StructuralParameter);
    assert_eq!(v("i8").start, [Value::Int(-128)]);
    assert_eq!(v("u32").start, [Value::UInt(4294967295)]);
    // 2^53 + 1 and 2^64 - 1 exactly (an f64 would round both).
    assert_eq!(v("i64").start, [Value::Int(9007199254740993)]);
    assert_eq!(v("u64").start, [Value::UInt(u64::MAX)]);
    assert_eq!(v("s").start, [Value::Str("hello".into())]);
    assert_eq!(v("bin").start, [Value::Bytes(vec![0x0a, 0xff])]);
    assert_eq!(v("tick").clock.as_ref().unwrap().interval_decimal, Some(0.01));
    assert_eq!(v("x").clocks, [15]);
    assert_eq!(m.type_def("Angle").unwrap().attrs.nominal, Some(Value::Float(1.0)));
    let o = &m.model_structure.outputs;
    assert_eq!(o[0].dependencies_kind.as_deref(), Some(&["dependent".to_string(), "constant".to_string()][..]));
    assert_eq!((o[1].value_reference, o[1].dependencies.clone()), (7, None));
}

#[test]
fn written_descriptions_read_back_to_the_same_description() {
    for xml in [FMI2, FMI3] {
        let m = read(xml).unwrap();
        let text = write(&m);
        let again = read(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(without_positions(again.clone()), without_positions(m), "{text}");
        assert_eq!(write(&again), text, "the writer is deterministic");
    }
}

fn refused(xml: &str) -> ReadError {
    read(xml).expect_err("must be refused")
}

#[test]
fn non_finite_and_overflowing_start_values_are_refused_by_name_with_line_and_column() {
    for bad in ["NaN", "INF", "-INF", "1e400", "nan"] {
        let xml = FMI2.replace(r#"<Real start="2" min="0"/>"#, &format!(r#"<Real start="{bad}" min="0"/>"#));
        let e = refused(&xml);
        let text = e.to_string();
        assert_eq!((e.line, e.column), (12, 107), "{text}");
        match &e.kind {
            ReadErrorKind::Bad { variable, attribute, value, allowed, .. } => {
                assert_eq!((variable.as_deref(), attribute.as_str(), value.as_str()), (Some("k"), "start", bad));
                assert!(allowed.contains("finite"), "{allowed}");
            }
            other => panic!("{other:?}"),
        }
        assert!(text.starts_with("12:107: <Real> of variable 'k' start=") && text.contains(bad), "{text}");
    }
    let f32_overflow = FMI3.replace(
        r#"<Float32 name="y" valueReference="3" causality="output"/>"#,
        r#"<Float32 name="y" valueReference="3" causality="input" start="1e39"/>"#,
    );
    assert!(refused(&f32_overflow).to_string().contains("Float32"));
    // A bound may be INF spelled out (unbounded), not NaN or an overflowing number.
    let inf_max = FMI2.replace(r#"min="0"/>"#, r#"min="0" max="INF"/>"#);
    assert_eq!(read(&inf_max).unwrap().variables[1].attrs.max, Some(Value::Float(f64::INFINITY)));
    assert!(matches!(refused(&FMI2.replace(r#"min="0"/>"#, r#"min="1e400"/>"#)).kind, ReadErrorKind::Bad { .. }));
    assert!(matches!(refused(&FMI2.replace(r#"min="0"/>"#, r#"min="NaN"/>"#)).kind, ReadErrorKind::Bad { .. }));
}

#[test]
fn integers_are_refused_outside_their_type() {
    for (from, to, ty) in [
        (r#"start="-128""#, r#"start="-129""#, "Int8"),
        (r#"start="255""#, r#"start="256""#, "UInt8"),
        (r#"start="4294967295""#, r#"start="-1""#, "UInt32"),
        (r#"start="18446744073709551615""#, r#"start="18446744073709551616""#, "UInt64"),
        (r#"start="9007199254740993""#, r#"start="1.5""#, "Int64"),
    ] {
        let e = refused(&FMI3.replacen(from, to, 1));
        let text = e.to_string();
        assert!(text.contains(ty) && text.contains(&to[7..to.len() - 1]), "{text}");
    }
    let e = refused(&FMI2.replace(r#"<Integer start="-3"/>"#, r#"<Integer start="3000000000"/>"#));
    assert!(e.to_string().contains("[-2147483648, 2147483647]"), "{e}");
}

#[test]
fn duplicate_value_references_and_names_are_refused_naming_both() {
    let e = refused(&FMI2.replace(r#"name="x" valueReference="3""#, r#"name="x" valueReference="1""#));
    assert_eq!(e.line, 15, "{e}");
    assert_eq!(
        e.kind,
        ReadErrorKind::DuplicateValueReference {
            value_reference: 1,
            first: "u".into(),
            first_line: 13,
            second: "x".into()
        }
    );
    assert!(e.to_string().contains("must be unique"));
    let e = refused(&FMI3.replace(r#"name="u8""#, r#"name="i8""#));
    assert!(matches!(e.kind, ReadErrorKind::DuplicateName { ref name, first_line: 11 } if name == "i8"), "{e}");
}

#[test]
fn references_elements_and_attributes_that_name_nothing_are_refused_with_positions() {
    let e =
        refused(&FMI2.replace(r#"<Unknown index="4" dependencies="3"/>"#, r#"<Unknown index="80" dependencies="3"/>"#));
    assert!(e.to_string().contains(r#"index="80""#) && e.to_string().contains("1..=10"), "{e}");
    assert_eq!(e.line, 23);
    let e = refused(&FMI3.replace(r#"dependencies="4 12""#, r#"dependencies="4 99""#));
    assert!(e.to_string().contains("\"99\""), "{e}");
    let e = refused(&FMI3.replace(r#"<Dimension valueReference="1"/>"#, r#"<Dimension valueReference="77"/>"#));
    assert!(e.to_string().contains("'J'") && e.to_string().contains("77"), "{e}");
    let e = refused(&FMI2.replace(r#"causality="input""#, r#"causality="inptu""#));
    assert!(e.to_string().contains("inptu") && e.to_string().contains("parameter, calculatedParameter"), "{e}");
    let e = refused(&FMI2.replace(r#"modelIdentifier="m""#, r#"modelIdentifier="../m""#));
    assert!(e.to_string().contains("a file name"), "{e}");
    let e = refused(&FMI3.replace("<Int8 ", "<Int9 ").replace("</Int8>", "</Int9>"));
    assert!(e.to_string().contains("<Int9> is not an element of <ModelVariables>"), "{e}");
    assert!(matches!(
        refused(r#"<fmiModelDescription fmiVersion="1.0" modelName="m" guid="g"/>"#).kind,
        ReadErrorKind::Version { .. }
    ));
    let e = refused("<fmiModelDescription fmiVersion=\"2.0\"\n  <CoSimulation");
    assert!(matches!(e.kind, ReadErrorKind::Xml { .. }) && e.line == 2, "{e}");
}

#[test]
fn the_size_bound_is_held_while_reading_and_named_in_the_message() {
    let opt = ReadOptions { max_bytes: 1000 };
    let e = read_from(FMI2.as_bytes(), &opt).unwrap_err();
    assert_eq!(e.kind, ReadErrorKind::TooLarge { size: 1001, limit: 1000 });
    assert!(e.to_string().contains("larger than 1000 bytes"), "{e}");
    // An endless source stops at the bound.
    let e = read_from(std::io::repeat(b' '), &opt).unwrap_err();
    assert!(matches!(e.kind, ReadErrorKind::TooLarge { limit: 1000, .. }));
    assert!(read_from(FMI2.as_bytes(), &ReadOptions::default()).is_ok());
}

/// Many variables, FMI 2 (with a ModelStructure entry per output) and FMI 3.
pub fn many(v: FmiVersion, n: usize) -> String {
    let mut x = String::new();
    match v {
        FmiVersion::Fmi2 => {
            x += r#"<fmiModelDescription fmiVersion="2.0" modelName="big" guid="g"><CoSimulation modelIdentifier="big"/><ModelVariables>"#;
            for i in 0..n {
                let c = if i % 2 == 0 { "input" } else { "output" };
                x += &format!("\n<ScalarVariable name=\"v{i}\" valueReference=\"{i}\" causality=\"{c}\"><Real start=\"0.5\"/></ScalarVariable>");
            }
            x += "</ModelVariables><ModelStructure><Outputs>";
            for i in (1..n).step_by(2) {
                x += &format!("<Unknown index=\"{}\" dependencies=\"{i}\"/>", i + 1);
            }
            x += "</Outputs></ModelStructure></fmiModelDescription>";
        }
        FmiVersion::Fmi3 => {
            x += r#"<fmiModelDescription fmiVersion="3.0" modelName="big" instantiationToken="g"><CoSimulation modelIdentifier="big"/><ModelVariables>"#;
            for i in 0..n {
                x += &format!("\n<Float64 name=\"v{i}\" valueReference=\"{i}\" causality=\"output\"/>");
            }
            x += "</ModelVariables><ModelStructure>";
            for i in 0..n {
                x += &format!("<Output valueReference=\"{i}\"/>");
            }
            x += "</ModelStructure></fmiModelDescription>";
        }
    }
    x
}

/// 300 000 variables. Not a speed target (that is in docs/fmi.md); a guard against a quadratic
/// step, which took over 120 s for this size: linear reading takes about a second here.
#[test]
fn three_hundred_thousand_variables_read_in_linear_time() {
    for v in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        let xml = many(v, 300_000);
        let t = std::time::Instant::now();
        let m = read(&xml).unwrap();
        let took = t.elapsed();
        assert_eq!(m.variables.len(), 300_000);
        assert_eq!(m.variables[299_999].position.0, 300_001);
        assert!(took.as_secs() < 30, "{v:?}: {took:?} for 300 000 variables");
        if v == FmiVersion::Fmi2 {
            assert_eq!(m.model_structure.outputs.last().unwrap().dependencies, Some(vec![299_998]));
        }
    }
}
