//! The build script of the `slosh` package (`build = ...` in Cargo.toml): tells the
//! program where Cargo leaves the FMU libraries, so that `src/main.rs` embeds them.
//!
//! The program depends on `slosh-roll-fmu` and `slosh-liquid-fmu`, whose `cdylib`
//! outputs (`libslosh_roll_fmu.so`, `libslosh_liquid_fmu.so`) Cargo writes into the
//! `deps/` folder of the profile it builds this package for, and a binary is linked only
//! after its dependencies are complete: so the binary's `include_bytes!` finds them
//! there, in every build (`cargo build`, `cargo test`, `cargo install`), and Cargo
//! rebuilds the binary when they change (the included files are in its dep-info). The
//! profile folder is three levels above this script's `OUT_DIR`
//! (`<target>/<profile>/build/slosh-<hash>/out`).

use std::path::Path;

fn main() {
    let out = std::env::var("OUT_DIR").expect("Cargo sets OUT_DIR for build scripts");
    let out = Path::new(&out);
    let build = out.ancestors().nth(2).expect("OUT_DIR is <target>/<profile>/build/<package>-<hash>/out");
    assert!(
        build.file_name().is_some_and(|n| n == "build"),
        "OUT_DIR = {} is not <target>/<profile>/build/<package>-<hash>/out: the FMU libraries cannot be located",
        out.display()
    );
    let deps = build.parent().expect("a profile folder above build/").join("deps");
    println!("cargo:rustc-env=SLOSH_FMU_LIBRARY_DIR={}", deps.display());
    println!("cargo:rerun-if-changed=src/embed_fmu_libraries.rs");
}
