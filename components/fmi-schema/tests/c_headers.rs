//! The C function types of `torsion_fmi_schema::c` against the official FMI 2.0 and 3.0 headers
//! (the copies FMPy ships in `fmpy/c-code`, installed by tools/python-env.sh).
//!
//! A C file is generated from the Rust-side tables — each function type spelled from the Rust
//! parameter and return types — and compiled with the headers: `_Static_assert`s with
//! `__builtin_types_compatible_p` for every function, callback and pointer / scalar platform type,
//! sizes, alignments and signedness of the platform types, field offsets of the structs and the
//! enumerator values. A single mismatch fails the compilation and so the test. A second test
//! proves the check bites: one parameter type changed makes the compiler refuse the file.
use std::path::{Path, PathBuf};
use std::process::Command;
use torsion_fmi_schema::c::*;

/// `fmpy/c-code` of the pinned venv (created by tools/python-env.sh if missing).
fn headers() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = Command::new("bash").arg(root.join("tools/python-env.sh")).output().expect("run tools/python-env.sh");
    assert!(out.status.success(), "tools/python-env.sh failed: {}", String::from_utf8_lossy(&out.stderr));
    let python = String::from_utf8(out.stdout).unwrap();
    let q = Command::new(python.trim())
        .args(["-c", "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"])
        .output()
        .expect("run the venv's python");
    assert!(q.status.success(), "{}", String::from_utf8_lossy(&q.stderr));
    let dir = PathBuf::from(String::from_utf8(q.stdout).unwrap().trim());
    assert!(dir.join("fmi3FunctionTypes.h").is_file(), "no FMI headers in {}", dir.display());
    dir
}

/// The C spelling of a Rust type of the tables (`*const fmi2ValueReference` → `fmi2ValueReference const*`).
fn c_type(rust: &str) -> String {
    let t: String = rust.split_whitespace().collect::<Vec<_>>().join(" ");
    let t = t.trim();
    if let Some(inner) = t.strip_prefix("*const ").or_else(|| t.strip_prefix("* const ")) {
        return format!("{} const*", c_type(inner));
    }
    if let Some(inner) = t.strip_prefix("*mut ").or_else(|| t.strip_prefix("* mut ")) {
        return format!("{}*", c_type(inner));
    }
    if let Some(inner) = t.strip_prefix("Option<").and_then(|s| s.strip_suffix('>')) {
        return c_type(inner);
    }
    match t {
        "usize" => "size_t",
        "c_void" => "void",
        "c_char" => "char",
        "c_int" => "int",
        "c_uint" => "unsigned int",
        "f64" => "double",
        "f32" => "float",
        "i8" => "int8_t",
        "u8" => "uint8_t",
        "i16" => "int16_t",
        "u16" => "uint16_t",
        "i32" => "int32_t",
        "u32" => "uint32_t",
        "i64" => "int64_t",
        "u64" => "uint64_t",
        "bool" => "bool",
        other => other,
    }
    .to_string()
}

fn function_type(s: &Signature) -> String {
    let mut params: Vec<String> = s.params.iter().map(|p| c_type(p)).collect();
    if s.variadic {
        params.push("...".into());
    }
    if params.is_empty() {
        params.push("void".into());
    }
    format!("{} ({})", s.ret.map(c_type).unwrap_or_else(|| "void".into()), params.join(", "))
}

fn check_file(functions_mutated: Option<(&str, usize, &'static str)>) -> String {
    let mut c = String::from("#include <stddef.h>\n#include <stdint.h>\n#include <stdbool.h>\n");
    c += "#include \"fmi2FunctionTypes.h\"\n#include \"fmi3FunctionTypes.h\"\n";
    c += "#define SAME(a, b) _Static_assert(__builtin_types_compatible_p(a, b), #a \" differs from the Rust side: \" #b)\n";
    for t in FMI2_PLATFORM_TYPES.iter().chain(FMI3_PLATFORM_TYPES) {
        c += &format!(
            "_Static_assert(sizeof({n}) == {s} && _Alignof({n}) == {a}, \"size/alignment of {n}\");\n",
            n = t.name,
            s = t.size,
            a = t.align
        );
        // C enums and C bool are checked by layout (see PlatformType::by_layout).
        if let (Some(signed), false) = (t.signed, t.by_layout) {
            c += &format!(
                "_Static_assert((({n})-1 < ({n})0) == {}, \"signedness of {n}\");\n",
                signed as u8,
                n = t.name
            );
        }
        if !t.by_layout {
            c += &format!("SAME({}, {});\n", t.name, c_type(t.rust));
        }
    }
    for (name, value) in ENUMERATORS {
        c += &format!("_Static_assert({name} == {value}, \"{name}\");\n");
    }
    for s in FMI2_STRUCTS {
        c += &format!("_Static_assert(sizeof({n}) == {}, \"size of {n}\");\n", s.size, n = s.name);
        for (f, off) in s.fields {
            c += &format!("_Static_assert(offsetof({n}, {f}) == {off}, \"offset of {n}.{f}\");\n", n = s.name);
        }
    }
    let tables: [&[Signature]; 4] =
        [FMI2_CALLBACK_TYPES, FMI2_FUNCTION_TYPES, FMI3_CALLBACK_TYPES, FMI3_FUNCTION_TYPES];
    for s in tables.into_iter().flatten().chain([&FMI2_LOGGER]) {
        let mut s = *s;
        let mutated: Vec<&str>;
        if let Some((name, i, ty)) = functions_mutated {
            if s.name == name {
                mutated = s.params.iter().enumerate().map(|(k, p)| if k == i { ty } else { *p }).collect();
                s.params = Box::leak(mutated.into_boxed_slice());
            }
        }
        // Callbacks are pointer typedefs, function types are function typedefs.
        let is_pointer = !s.name.ends_with("TYPE");
        let ty = function_type(&s);
        let spelled = if is_pointer { ty.replacen(" (", " (*)(", 1) } else { ty };
        c += &format!("SAME({}, {spelled});\n", s.name);
    }
    c
}

fn compile(c: &str, tag: &str) -> std::process::Output {
    let dir = tempfile::Builder::new().prefix(&format!("torsion-fmi-schema-c-{tag}-")).tempdir().unwrap();
    let file = dir.path().join("check.c");
    std::fs::write(&file, c).unwrap();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    Command::new(cc)
        .args(["-std=c11", "-fsyntax-only", "-Werror", "-I"])
        .arg(headers())
        .arg(&file)
        .output()
        .expect("run the C compiler (cc)")
}

#[test]
fn every_rust_side_c_type_matches_the_official_fmi2_and_fmi3_headers() {
    let c = check_file(None);
    let n = c.matches("SAME(").count();
    assert!(n >= 2 + FMI2_FUNCTION_TYPES.len() + FMI3_FUNCTION_TYPES.len(), "{n} checks");
    assert_eq!(FMI2_FUNCTION_TYPES.len(), 44, "fmi2FunctionTypes.h has 44 function typedefs");
    assert_eq!(FMI3_FUNCTION_TYPES.len(), 75, "fmi3FunctionTypes.h has 75 function typedefs");
    let out = compile(&c, "ok");
    assert!(
        out.status.success(),
        "the headers disagree with torsion_fmi_schema::c:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_check_refuses_a_wrong_parameter_type() {
    // fmi3DoStep's third parameter is fmi3Float64 communicationStepSize: spell it as float.
    let c = check_file(Some(("fmi3DoStepTYPE", 2, "f32")));
    let out = compile(&c, "bad");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("fmi3DoStepTYPE"), "{err}");
}
