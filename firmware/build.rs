//! Gives each binary its memory layout: cortex-m-rt's `link.x` includes
//! `memory.x` from the linker's search path, so each layout goes into a
//! folder of its own as `memory.x`, and each binary gets that folder on its
//! link line. No file of the package itself may be called `memory.x`: the
//! linker looks in its working directory (the package root) first, so
//! that one would win for every binary. The QEMU mps2-an386 binaries get
//! `memory-mps2-an386.x`; the STM32F405 board's binary (`--features
//! board-stm32f405`) gets `memory-stm32f405.x`.

use std::path::PathBuf;

/// Layout file, folder under OUT_DIR, the binaries linked with it.
const LAYOUTS: &[(&str, &str, &[&str])] = &[
    (
        "memory-mps2-an386.x",
        "mps2-an386",
        &["gaitlab-firmware", "golden", "bench"],
    ),
    ("memory-stm32f405.x", "stm32f405", &["stm32f405"]),
];

fn main() {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    for (file, folder, bins) in LAYOUTS {
        let dir = out.join(folder);
        std::fs::create_dir_all(&dir).expect("OUT_DIR is writable");
        std::fs::copy(file, dir.join("memory.x")).expect("the layout file is readable");
        for bin in *bins {
            println!("cargo:rustc-link-arg-bin={bin}=-L{}", dir.display());
        }
        println!("cargo:rerun-if-changed={file}");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
