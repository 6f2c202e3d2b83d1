//! Binds Debian's MuJoCo 2.2 (`libmujoco-dev`) with bindgen and compiles the small C guard that
//! turns MuJoCo's fatal errors into return codes (see `src/mujoco/guard.c`).
//!
//! Where a prerequisite is missing the build stops with one line naming the Debian packages.

use std::path::{Path, PathBuf};

const PACKAGES: &str =
    "libmujoco-dev libclang-dev libosmesa6-dev libegl-dev libegl-mesa0 libgl1-mesa-dri";

fn stop(what: &str) -> ! {
    eprintln!("error: {what}; install it with: apt-get install -y {PACKAGES}");
    std::process::exit(1);
}

fn main() {
    let include_dir = PathBuf::from(
        std::env::var("MUJOCO_INCLUDE_DIR").unwrap_or_else(|_| "/usr/include".into()),
    );
    let lib_dirs: Vec<PathBuf> = match std::env::var("MUJOCO_LIB_DIR") {
        Ok(dir) => vec![dir.into()],
        Err(_) => [
            "/usr/lib/x86_64-linux-gnu",
            "/usr/lib/aarch64-linux-gnu",
            "/usr/lib",
        ]
        .iter()
        .map(PathBuf::from)
        .collect(),
    };
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=MUJOCO_LIB_DIR");
    println!("cargo:rerun-if-changed=src/mujoco/guard.c");
    println!("cargo:rerun-if-changed=src/mujoco/wrapper.h");

    if !include_dir.join("mujoco/mujoco.h").is_file() {
        stop(&format!(
            "MuJoCo 2.2 header {} not found",
            include_dir.join("mujoco/mujoco.h").display()
        ));
    }
    let Some(lib_dir) = lib_dirs.iter().find(|d| d.join("libmujoco.so").exists()) else {
        stop("libmujoco.so not found (searched /usr/lib/*, or set MUJOCO_LIB_DIR)");
    };
    println!("cargo:rustc-link-search=native={}", lib_dir.display());
    println!("cargo:rustc-link-lib=dylib=mujoco");

    generate_bindings(&include_dir);

    cc::Build::new()
        .file("src/mujoco/guard.c")
        .include(&include_dir)
        .flag_if_supported("-std=c11")
        .warnings(true)
        .compile("m3_mujoco_guard");
}

fn generate_bindings(include_dir: &Path) {
    let builder = bindgen::Builder::default()
        .header("src/mujoco/wrapper.h")
        .clang_arg(format!("-I{}", include_dir.display()))
        .allowlist_function("mj.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj.*")
        .prepend_enum_name(false)
        .layout_tests(false)
        .derive_default(true)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));
    // bindgen panics when it cannot load libclang; turn that into the one-line message.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let generated =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || builder.generate()));
    std::panic::set_hook(default_hook);
    let bindings = match generated {
        Ok(Ok(bindings)) => bindings,
        Ok(Err(e)) => stop(&format!("bindgen could not parse <mujoco/mujoco.h> ({e})")),
        Err(_) => stop("libclang (needed by bindgen) not found"),
    };
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    if let Err(e) = bindings.write_to_file(out.join("mujoco_bindings.rs")) {
        panic!("cannot write the MuJoCo bindings to OUT_DIR: {e}");
    }
}
