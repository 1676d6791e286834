//! The repository's layering: no module imports from a module above it. Every crate's
//! module graph is acyclic (`ssrl_tests::layering`: uses, paths and intra-doc links
//! between sibling modules), the host crates keep their files under 800 lines, and
//! each host crate's direct dependencies stay within what its `lib.rs` says it may
//! use. Cargo keeps the crate graph itself acyclic.

use std::path::{Path, PathBuf};

use ssrl_tests::layering::{Reading, read_crate, rust_files};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Every crate of the repository with its sources under `src/`, and how its
/// references are read. `ssrl-link` is read for code only: its documentation still
/// links from lower modules to higher ones (e.g. `robot` to `brain`); its code is
/// acyclic like every other crate's.
const CRATES: [(&str, Reading); 12] = [
    ("ssrl-proximity", Reading::CodeAndDocs),
    ("ssrl-arena", Reading::CodeAndDocs),
    ("ssrl-lab", Reading::CodeAndDocs),
    ("ssrl-remote", Reading::CodeAndDocs),
    ("sim-host", Reading::CodeAndDocs),
    ("ssrl-store", Reading::CodeAndDocs),
    ("epuck2", Reading::CodeAndDocs),
    ("tests", Reading::CodeAndDocs),
    ("firmware-example", Reading::CodeAndDocs),
    ("firmware-epuck2", Reading::CodeAndDocs),
    ("ssrl-nostd", Reading::CodeAndDocs),
    ("ssrl-link", Reading::CodeOnly),
];

/// The host crates: the sensor model, the simulator, the lab, the robots' link and the
/// command line.
const HOST_CRATES: [&str; 5] = [
    "ssrl-proximity",
    "ssrl-arena",
    "ssrl-lab",
    "ssrl-remote",
    "sim-host",
];

/// The most lines a host source file may have.
const MAX_LINES: usize = 800;

#[test]
fn no_crate_has_an_import_cycle_between_its_modules() {
    let mut cycles = Vec::new();
    for (name, reading) in CRATES {
        let src = root().join(name).join("src");
        // The library (or the binary at src/main.rs), and each binary in a folder of
        // its own under src/bin/ (a crate of its own).
        let mut roots = vec![(name.to_string(), src.clone())];
        if let Ok(bins) = std::fs::read_dir(src.join("bin")) {
            for bin in bins {
                let path = bin.unwrap().path();
                if path.is_dir() {
                    let bin_name = path.file_name().unwrap().to_string_lossy().into_owned();
                    roots.push((format!("{name} (bin {bin_name})"), path));
                }
            }
        }
        for (label, src) in roots {
            let graph = read_crate(&src, reading).unwrap_or_else(|e| panic!("{label}: {e}"));
            assert!(
                !graph.modules.is_empty(),
                "{label}: no sources found under {}",
                src.display()
            );
            if let Some(cycle) = graph.cycle() {
                cycles.push(format!("{label}: {cycle}"));
            }
        }
    }
    assert!(
        cycles.is_empty(),
        "modules import each other in a cycle (order them so that each imports only from modules below it):\n{}",
        cycles.join("\n")
    );
}

#[test]
fn no_host_source_file_is_over_800_lines() {
    let mut long = Vec::new();
    let mut files = Vec::new();
    for name in HOST_CRATES {
        for part in ["src", "tests", "examples", "benches"] {
            rust_files(&root().join(name).join(part), &mut files);
        }
    }
    assert!(files.len() > 40, "found only {} files", files.len());
    for file in files {
        let lines = std::fs::read_to_string(&file).unwrap().lines().count();
        if lines > MAX_LINES {
            long.push(format!("{} ({lines} lines)", file.display()));
        }
    }
    assert!(
        long.is_empty(),
        "host source files over {MAX_LINES} lines (split them by concept):\n{}",
        long.join("\n")
    );
}

/// The names of `[dependencies]` (not dev-dependencies) in a Cargo.toml.
fn dependencies(name: &str) -> Vec<String> {
    let text = std::fs::read_to_string(root().join(name).join("Cargo.toml")).unwrap();
    let mut inside = false;
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            inside = line == "[dependencies]";
            continue;
        }
        if inside
            && !line.starts_with('#')
            && let Some((dep, _)) = line.split_once('=')
        {
            out.push(dep.trim().to_string());
        }
    }
    out
}

#[test]
fn each_host_crate_depends_only_on_what_its_lib_rs_allows() {
    let refused: [(&str, &[&str]); 3] = [
        (
            "ssrl-arena",
            &[
                "ssrl-lab",
                "ssrl-remote",
                "sim-host",
                "ssrl-link",
                "clap",
                "plotters",
                "rayon",
                "toml",
                "serde_json",
                "csv",
                "statrs",
                "indicatif",
                "ctrlc",
                "ratatui",
                "crossterm",
            ],
        ),
        (
            "ssrl-lab",
            &[
                "ssrl-remote",
                "sim-host",
                "ssrl-link",
                "clap",
                "indicatif",
                "ctrlc",
                "ratatui",
                "crossterm",
            ],
        ),
        (
            "ssrl-remote",
            &[
                "sim-host",
                "clap",
                "indicatif",
                "ctrlc",
                "ratatui",
                "crossterm",
            ],
        ),
    ];
    for (name, refused) in refused {
        let deps = dependencies(name);
        assert!(deps.iter().any(|d| d == "ssrl-nostd"), "{name}: {deps:?}");
        for dep in refused {
            assert!(
                !deps.iter().any(|d| d == dep),
                "{name} may not depend on {dep} (see its src/lib.rs)"
            );
        }
    }
}

#[test]
fn the_proximity_model_depends_on_no_crate_of_this_repository() {
    let deps = dependencies("ssrl-proximity");
    assert!(deps.iter().any(|d| d == "nalgebra"), "{deps:?}");
    for dep in &deps {
        assert!(
            ["nalgebra", "rand_core", "libm"].contains(&dep.as_str()),
            "ssrl-proximity may depend on nalgebra, rand_core and libm only (its src/lib.rs), not {dep}"
        );
    }
}
