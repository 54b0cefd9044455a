//! The FMU host of `torsion_fmu::isolate` for programs that are not their own host
//! (found next to them, or named by `$TORSION_FMU_HOST`). Started by the proxy as
//! `torsion-fmu-host __torsion-fmu-host`; run by hand it says what it is.
#![forbid(unsafe_code)]

fn main() {
    torsion_fmu::isolate::serve_if_host();
    eprintln!(
        "torsion-fmu-host: the FMU host process of torsion's isolated FMU instances; it is started by torsion, \
         not by hand"
    );
    std::process::exit(2);
}
