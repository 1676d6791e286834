//! A crate's module graph read from its sources, and the cycle in it if there is one:
//! what `tests/tests/layering.rs` checks for every crate of the repository.
//!
//! A module `a` depends on a module `b` of the same crate when its file names `b`:
//! `use crate::b::…`, `crate::{b, …}`, `super::b` (relative to where it is written,
//! inline `mod tests { … }` blocks included), a path in code, or an intra-doc link
//! such as ``[`crate::b::Item`]`` — a module that documents itself by a module above it
//! knows that module, and a link is an import for rustdoc. A reference between a
//! module and its own ancestor or descendant (a parent re-exporting its children, a
//! child using its parent's items) is containment, not layering, and is left out;
//! every other reference is an edge between the two siblings under their nearest
//! common ancestor (`sweep::plan` → `sweep::record` is an edge between `plan` and
//! `record` under `sweep`; `experiment` → `conditions::x` one between `experiment` and
//! `conditions` under the crate root). Each such level must be acyclic: then the
//! modules can be ordered so that every one imports only from modules below it.
//!
//! The reading is textual (no parser): it is exact for rustfmt-formatted sources,
//! which every crate here is (`cargo fmt --check` in CI).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};

/// A module's path inside its crate: empty for the crate root, `["sweep", "plan"]` for
/// `src/sweep/plan.rs`.
pub type ModulePath = Vec<String>;

/// Where a reference was seen.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Evidence {
    /// The file, as given to [`read_crate`] joined with its path under `src`.
    pub file: PathBuf,
    /// 1-based line.
    pub line: usize,
    /// The line, trimmed.
    pub text: String,
}

/// The edges among the children of one module: child → child → the first reference
/// seen.
pub type Level = BTreeMap<String, BTreeMap<String, Evidence>>;

/// A crate's module graph: for every module that has children, the edges among them.
#[derive(Clone, Debug, Default)]
pub struct ModuleGraph {
    /// The modules found, with their files.
    pub modules: BTreeMap<ModulePath, PathBuf>,
    /// Parent module → the edges among its children.
    pub levels: BTreeMap<ModulePath, Level>,
}

/// What a cycle is reported as: the level it is at and the modules around it, each
/// edge with its evidence.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cycle {
    /// The parent module (empty: the crate root).
    pub parent: ModulePath,
    /// The modules of the cycle, the first repeated at the end.
    pub modules: Vec<String>,
    /// One reference per edge of the cycle.
    pub evidence: Vec<Evidence>,
}

impl fmt::Display for Cycle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let prefix = if self.parent.is_empty() {
            String::new()
        } else {
            format!("{}::", self.parent.join("::"))
        };
        let names: Vec<String> = self
            .modules
            .iter()
            .map(|m| format!("{prefix}{m}"))
            .collect();
        write!(f, "{}", names.join(" -> "))?;
        for (pair, e) in self.modules.windows(2).zip(&self.evidence) {
            write!(
                f,
                "\n    {prefix}{} -> {prefix}{}: {}:{}: {}",
                pair[0],
                pair[1],
                e.file.display(),
                e.line,
                e.text
            )?;
        }
        Ok(())
    }
}

/// Which references count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reading {
    /// Code and comments (doc links among them): the layering this repository keeps.
    CodeAndDocs,
    /// Code only: lines that are comments are skipped.
    CodeOnly,
}

/// Every `.rs` file under `src` (a crate's `src` folder) as a module path; `src/bin`
/// (other crates) is left out.
pub fn modules(src: &Path) -> std::io::Result<BTreeMap<ModulePath, PathBuf>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir)? {
            let path = entry?.path();
            let rel = path.strip_prefix(src).unwrap_or(&path).to_path_buf();
            if path.is_dir() {
                if rel != Path::new("bin") {
                    stack.push(path);
                }
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let mut parts: Vec<String> = rel
                .with_extension("")
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            if parts.last().is_some_and(|p| p == "mod") {
                parts.pop();
            }
            if parts == ["lib"] || parts == ["main"] {
                parts.clear();
            }
            out.insert(parts, path);
        }
    }
    Ok(out)
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The module paths named right after `crate::` or `super::` at `rest`: one path, or
/// each top-level item of a `{…}` group (which may span lines).
fn paths_after(rest: &str) -> Vec<Vec<String>> {
    if let Some(group) = rest.strip_prefix('{') {
        let mut depth = 0usize;
        let mut items = vec![String::new()];
        for c in group.chars() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => break,
                '}' => depth -= 1,
                ',' if depth == 0 => items.push(String::new()),
                _ => {}
            }
            if depth == 0
                && c != ','
                && c != '}'
                && let Some(last) = items.last_mut()
            {
                last.push(c);
            }
        }
        items
            .iter()
            .filter_map(|item| {
                let path = simple_path(item.trim());
                (!path.is_empty() && path[0] != "self").then_some(path)
            })
            .collect()
    } else {
        let path = simple_path(rest);
        if path.is_empty() { vec![] } else { vec![path] }
    }
}

/// `a::b::C…` → `["a", "b", "C"]`: the identifiers joined by `::` at the start.
fn simple_path(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    loop {
        let end = rest.find(|c: char| !is_ident_char(c)).unwrap_or(rest.len());
        if end == 0 {
            break;
        }
        out.push(rest[..end].to_string());
        match rest[end..].strip_prefix("::") {
            Some(next) if next.starts_with(|c: char| is_ident_char(c)) => rest = next,
            _ => break,
        }
    }
    out
}

/// The references of one file (of module `module`) to modules of the crate: target
/// path and where.
fn references(
    text: &str,
    module: &[String],
    file: &Path,
    reading: Reading,
) -> Vec<(ModulePath, Evidence)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    // Indentations of the inline `mod x {` blocks the current line is in.
    let mut inline: Vec<usize> = Vec::new();
    for (n, line) in lines.iter().enumerate() {
        let indent = line.len() - line.trim_start().len();
        if inline.last() == Some(&indent) && line.trim() == "}" {
            inline.pop();
            continue;
        }
        let trimmed = line.trim_start();
        let code = trimmed
            .strip_prefix("pub(crate) ")
            .or_else(|| trimmed.strip_prefix("pub "))
            .unwrap_or(trimmed);
        if code.starts_with("mod ") && code.trim_end().ends_with('{') {
            inline.push(indent);
            continue;
        }
        if reading == Reading::CodeOnly && trimmed.starts_with("//") {
            continue;
        }
        let mut at = 0;
        while let Some(found) = line[at..].find("::") {
            let colons = at + found;
            at = colons + 2;
            let before = &line[..colons];
            let start = before
                .rfind(|c: char| !is_ident_char(c))
                .map_or(0, |i| i + 1);
            let word = &before[start..];
            if (word != "crate" && word != "super") || before[..start].ends_with("::") {
                continue; // not a path's first segment (`x::crate::`, `self::super::`)
            }
            // The whole `super::super::…` chain.
            let mut hops = usize::from(word == "super");
            while word == "super" && line[at..].starts_with("super::") {
                at += "super::".len();
                hops += 1;
            }
            let base: Vec<String> = if word == "crate" {
                Vec::new()
            } else {
                let hops = hops.saturating_sub(inline.len());
                if hops == 0 {
                    continue; // a test module's `super::`: its own file's module
                }
                module[..module.len().saturating_sub(hops)].to_vec()
            };
            // A `{` group may go on over the next lines (rustfmt's long `use`s).
            let rest = if line[at..].starts_with('{') {
                let mut text = line[at..].to_string();
                for next in lines.iter().skip(n + 1).take(40) {
                    text.push('\n');
                    text.push_str(next);
                }
                text
            } else {
                line[at..].to_string()
            };
            for path in paths_after(&rest) {
                let mut full = base.clone();
                full.extend(path);
                out.push((
                    full,
                    Evidence {
                        file: file.to_path_buf(),
                        line: n + 1,
                        text: line.trim().to_string(),
                    },
                ));
            }
        }
    }
    out
}

/// Reads the crate whose sources are under `src` into its module graph.
pub fn read_crate(src: &Path, reading: Reading) -> std::io::Result<ModuleGraph> {
    let modules = modules(src)?;
    let mut levels: BTreeMap<ModulePath, Level> = BTreeMap::new();
    for (module, file) in &modules {
        let text = std::fs::read_to_string(file)?;
        for (full, evidence) in references(&text, module, file, reading) {
            // The module named: the longest prefix of the path that is one.
            let Some(target) = (0..=full.len())
                .rev()
                .map(|k| full[..k].to_vec())
                .find(|p| modules.contains_key(p))
            else {
                continue;
            };
            let common = module
                .iter()
                .zip(&target)
                .take_while(|(a, b)| a == b)
                .count();
            if common == module.len() || common == target.len() {
                continue; // self, ancestor or descendant
            }
            levels
                .entry(module[..common].to_vec())
                .or_default()
                .entry(module[common].clone())
                .or_default()
                .entry(target[common].clone())
                .or_insert(evidence);
        }
    }
    Ok(ModuleGraph { modules, levels })
}

/// A cycle of `edges` (node → the nodes it depends on), the first node repeated at
/// the end, or `None` when the graph is acyclic. Deterministic: nodes are visited in
/// order.
pub fn find_cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    #[derive(Clone, Copy, PartialEq)]
    enum State {
        Open,
        Done,
    }
    fn visit(
        node: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, State>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(node.to_string(), State::Open);
        stack.push(node.to_string());
        for next in edges.get(node).into_iter().flatten() {
            match state.get(next.as_str()) {
                Some(State::Open) => {
                    let from = stack.iter().position(|n| n == next).unwrap_or(0);
                    let mut cycle = stack[from..].to_vec();
                    cycle.push(next.clone());
                    return Some(cycle);
                }
                Some(State::Done) => {}
                None => {
                    if let Some(cycle) = visit(next, edges, state, stack) {
                        return Some(cycle);
                    }
                }
            }
        }
        stack.pop();
        state.insert(node.to_string(), State::Done);
        None
    }
    let mut state = BTreeMap::new();
    for node in edges.keys() {
        if !state.contains_key(node.as_str())
            && let Some(cycle) = visit(node, edges, &mut state, &mut Vec::new())
        {
            return Some(cycle);
        }
    }
    None
}

impl ModuleGraph {
    /// The first cycle at any level, with the evidence of each of its edges.
    pub fn cycle(&self) -> Option<Cycle> {
        for (parent, level) in &self.levels {
            let edges = level
                .iter()
                .map(|(from, to)| (from.clone(), to.keys().cloned().collect()))
                .collect();
            if let Some(modules) = find_cycle(&edges) {
                let evidence = modules
                    .windows(2)
                    .map(|pair| level[&pair[0]][&pair[1]].clone())
                    .collect();
                return Some(Cycle {
                    parent: parent.clone(),
                    modules,
                    evidence,
                });
            }
        }
        None
    }
}

/// Appends every `.rs` file under `dir` to `out`, depth first, leaving out build
/// folders (`target`) and hidden ones; a `dir` that does not exist adds nothing. What
/// the source checks (`tests/tests/layering.rs`, `tests/tests/seed_protocol.rs`) read.
pub fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries {
        let path = entry.expect("a readable folder entry").path();
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        if path.is_dir() {
            if name != "target" && !name.starts_with('.') {
                rust_files(&path, out);
            }
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(edges: &[(&str, &str)]) -> BTreeMap<String, BTreeSet<String>> {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            g.entry(a.to_string()).or_default().insert(b.to_string());
            g.entry(b.to_string()).or_default();
        }
        g
    }

    #[test]
    fn a_cycle_is_found_and_named_in_order() {
        let g = graph(&[("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")]);
        assert_eq!(
            find_cycle(&g),
            Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
        );
        let two = graph(&[("x", "y"), ("y", "x")]);
        assert_eq!(
            find_cycle(&two),
            Some(vec!["x".into(), "y".into(), "x".into()])
        );
    }

    #[test]
    fn an_acyclic_graph_has_none() {
        let g = graph(&[("a", "b"), ("a", "c"), ("b", "d"), ("c", "d")]);
        assert_eq!(find_cycle(&g), None);
        assert_eq!(find_cycle(&BTreeMap::new()), None);
    }

    fn refs(text: &str, module: &[&str]) -> Vec<String> {
        let module: Vec<String> = module.iter().map(|m| m.to_string()).collect();
        references(text, &module, Path::new("x.rs"), Reading::CodeAndDocs)
            .into_iter()
            .map(|(p, _)| p.join("::"))
            .collect()
    }

    #[test]
    fn references_are_read_from_uses_groups_super_and_doc_links() {
        assert_eq!(refs("use crate::a::B;", &["x"]), ["a::B"]);
        assert_eq!(
            refs("use crate::{a::B, c, self as d};", &["x"]),
            ["a::B", "c"]
        );
        assert_eq!(
            refs("use crate::{\n    a::{B, C},\n    d::E,\n};", &["x"]),
            ["a", "d::E"]
        );
        assert_eq!(refs("use super::y::Z;", &["p", "x"]), ["p::y::Z"]);
        assert_eq!(refs("use super::super::q;", &["p", "x"]), ["q"]);
        assert_eq!(refs("/// See [`crate::b::f`].", &["x"]), ["b::f"]);
        assert_eq!(
            refs("let v = ssrl_lab::crate_like::x;", &["x"]),
            [] as [&str; 0]
        );
        // Inside a test module, `super::` is the file's own module.
        assert_eq!(
            refs(
                "mod tests {\n    use super::*;\n    use super::super::w;\n}\nuse super::v;",
                &["p", "x"]
            ),
            ["p::w", "p::v"]
        );
    }

    #[test]
    fn a_cycle_in_a_synthetic_crate_is_reported_with_its_lines() {
        let dir = std::env::temp_dir().join(format!("ssrl-layering-{}", std::process::id()));
        let src = dir.join("src");
        std::fs::create_dir_all(src.join("s")).unwrap();
        let write = |p: &str, t: &str| std::fs::write(src.join(p), t).unwrap();
        write(
            "lib.rs",
            "pub mod a;\npub mod b;\npub mod s;\npub use a::A;\n",
        );
        write("a.rs", "use crate::b::B;\npub struct A;\n");
        write(
            "b.rs",
            "pub struct B;\n/// Used by [`crate::a::A`].\npub fn f() {}\n",
        );
        write("s/mod.rs", "mod p;\nmod q;\npub use p::P;\n");
        write("s/p.rs", "use super::q::Q;\npub struct P;\n");
        write("s/q.rs", "use crate::a::A;\npub struct Q;\n");
        let graph = read_crate(&src, Reading::CodeAndDocs).unwrap();
        let cycle = graph.cycle().expect("a -> b -> a");
        assert_eq!(cycle.parent, Vec::<String>::new());
        assert_eq!(cycle.modules, ["a", "b", "a"]);
        assert_eq!(cycle.evidence[1].line, 2);
        let shown = cycle.to_string();
        assert!(shown.starts_with("a -> b -> a\n"), "{shown}");
        assert!(
            shown.contains("b.rs:2: /// Used by [`crate::a::A`]."),
            "{shown}"
        );
        // Code only, the doc link does not count: no cycle; `s::q -> a` is an edge
        // at the root (s -> a), `s::p -> s::q` one under `s`.
        let code = read_crate(&src, Reading::CodeOnly).unwrap();
        assert!(code.cycle().is_none());
        assert!(code.levels[&Vec::<String>::new()]["s"].contains_key("a"));
        assert!(code.levels[&vec!["s".to_string()]]["p"].contains_key("q"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
